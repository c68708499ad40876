"""The examples run and do what they say."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.parametrize("name", ["plan_and_verify.py", "direct_servo_vs_planner.py"])
def test_example_runs(name, tmp_path):
    res = subprocess.run(
        [sys.executable, str(EXAMPLES / name)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=3600,  # generous: on a loaded machine the near-singularity plan takes minutes
    )
    assert res.returncode == 0, res.stdout + res.stderr
    assert "success" in res.stdout
