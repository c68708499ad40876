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
