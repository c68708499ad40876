"""Shared fixtures: seeded generators and random free-floating states."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from reactionless.robot import FreeFloatingRobot


@pytest.fixture(scope="session")
def robot() -> FreeFloatingRobot:
    return FreeFloatingRobot.builtin("table1")


@pytest.fixture(scope="session")
def physical_robot() -> FreeFloatingRobot:
    return FreeFloatingRobot.builtin("physical")


def random_configuration(robot: FreeFloatingRobot, rng: np.random.Generator) -> np.ndarray:
    """Joint angles uniform within the limits, base anywhere within 2 m, any attitude."""
    theta = rng.uniform(robot.lower, robot.upper)
    quat = rng.normal(size=4)
    return robot.configuration(theta, rng.uniform(-2, 2, size=3), quat)


def run_cli(*args: str, cwd=None, timeout: float = 120, **kw) -> subprocess.CompletedProcess:
    """``python -m reactionless.cli ARGS`` in a subprocess, output captured as text."""
    return subprocess.run(
        [sys.executable, "-m", "reactionless.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=os.environ | {"PYTHONWARNINGS": "ignore"},
        timeout=timeout,
        **kw,
    )


# -- waiting on events (tests pass on a loaded machine: no sleep-then-assert) ---------------------
#: how long a test waits for an event before it fails [s]: generous, for a loaded machine
PATIENCE = 300.0


def wait_until(predicate, what: str, timeout: float = PATIENCE, proc=None) -> None:
    """Poll ``predicate()`` until it is true; fail after ``timeout`` seconds, or at once when
    ``proc`` (a subprocess) exits first, naming ``what`` was awaited."""
    import time

    deadline = time.monotonic() + timeout
    while not predicate():
        if proc is not None and proc.poll() is not None:
            out, err = proc.communicate()
            raise AssertionError(f"the process exited ({proc.returncode}) before {what}: {err}")
        if time.monotonic() > deadline:
            raise AssertionError(f"no {what} within {timeout:.0f} s")
        time.sleep(0.05)


def interrupt_when(proc, predicate, what: str, timeout: float = 120) -> str:
    """Wait until ``predicate()`` (an event such as a first row written), send SIGINT to
    ``proc``, and return its stderr. Asserts the interrupted exit: code 130, an "interrupted"
    line, no traceback. ``timeout`` bounds the exit after the signal: exiting within it while
    work is left means the workers were stopped, not waited for."""
    import signal

    try:
        wait_until(predicate, what, proc=proc)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    return err


def wait_for_line(proc, text: str, timeout: float = PATIENCE) -> list[str]:
    """Read ``proc``'s stderr (a text pipe) until a line containing ``text``; returns the lines
    read. The process is killed after ``timeout`` seconds (the test then fails)."""
    import threading

    lines: list[str] = []
    timer = threading.Timer(timeout, proc.kill)
    timer.start()
    try:
        for line in proc.stderr:
            lines.append(line)
            if text in line:
                return lines
    finally:
        timer.cancel()
    raise AssertionError(f"no line with {text!r} on stderr: {''.join(lines)}")


#: python -c code: the CLI, announcing "planning started" on stderr at the planner's first
#: progress report (the event tests wait for before they send a signal)
ANNOUNCING_CLI = """
import sys
from reactionless.planner import ImageSpaceRRT
from reactionless.cli import main

_plan = ImageSpaceRRT.plan


def plan(self, *args, progress=None, **kw):
    said = []

    def tick(p):
        if not said:
            said.append(1)
            sys.stderr.write("planning started\\n")
            sys.stderr.flush()
        if progress is not None:
            progress(p)

    return _plan(self, *args, progress=tick, **kw)


ImageSpaceRRT.plan = plan
sys.exit(main(sys.argv[1:]))
"""


# -- optional MuJoCo (extra [sim]): skipped with the reason, never in CI ------------------------
IN_CI = os.environ.get("CI") == "true"


def require_mujoco():
    """The ``mujoco`` module for a test module that needs it (call at module level, before
    importing ``reactionless.execution``): offscreen EGL rendering by default; without MuJoCo
    the module is skipped with the reason, except in CI (``CI=true``), where it fails."""
    os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: no display needed
    try:
        import mujoco
    except ImportError:  # pragma: no cover - depends on the installation
        reason = "mujoco is not installed (pip install '.[sim]')"
        if IN_CI:
            pytest.fail(f"{reason}: CI must run the MuJoCo tests", pytrace=False)
        pytest.skip(reason, allow_module_level=True)
    return mujoco


@pytest.fixture(scope="session")
def short_plan(tmp_path_factory):
    """The first 0.8 s of a plan of ``symmetric-physical`` (file and in memory): what the
    execution tests fly."""
    from reactionless.planfile import PlanFile, read_plan, write_plan
    from reactionless.planner import ImageSpaceRRT
    from reactionless.scenario import load_scenario

    sc = load_scenario("symmetric-physical")
    res = ImageSpaceRRT(sc.system(), sc.options).plan(sc.q_init, sc.desired_features, seed=0)
    path = tmp_path_factory.mktemp("exec") / "plan.npz"
    write_plan(path, res, sc.robot, sc.mounts, sc.options, sc.data)
    plan = read_plan(path)
    n = 9
    per_sample = {k for k, v in plan.arrays.items() if v.ndim >= 1 and len(v) == plan.n_samples}
    arrays = {k: (v[:n] if k in per_sample else v) for k, v in plan.arrays.items()}
    return path, PlanFile(str(path), arrays, plan.meta)
