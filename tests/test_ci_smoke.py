"""The smoke step of .ci/run can fail: run with a stand-in ``reactionless`` on PATH, it fails
when ``plan`` exits non-zero, writes no plan or the plan does not verify, and passes otherwise."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _smoke_section() -> str:
    text = (ROOT / ".ci" / "run").read_text()
    start = text.index('echo "== smoke')
    end = text.index('echo "== pytest')
    return text[start:end]


FAKE = """#!/usr/bin/env bash
case "$1" in
  plan) [ "{writes}" = 1 ] && echo plan > plan.npz; exit {plan_rc} ;;
  verify) exit {verify_rc} ;;
  *) echo "usage: reactionless {{robot,plan,verify}}"; exit 0 ;;
esac
"""


def _run(tmp_path, plan_rc=0, writes=1, verify_rc=0):
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake = bin_dir / "reactionless"
    fake.write_text(FAKE.format(plan_rc=plan_rc, writes=writes, verify_rc=verify_rc))
    fake.chmod(0o755)
    script = "set -euo pipefail\n" + _smoke_section()
    env = os.environ | {"PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}"}
    return subprocess.run(
        ["bash", "-c", script], env=env, capture_output=True, text=True, timeout=120
    )


def test_smoke_passes_when_the_quick_start_works(tmp_path):
    assert _run(tmp_path).returncode == 0


@pytest.mark.parametrize(
    "broken", [{"plan_rc": 1}, {"plan_rc": 2}, {"writes": 0}, {"verify_rc": 1}]
)
def test_smoke_fails_when_the_quick_start_breaks(tmp_path, broken):
    p = _run(tmp_path, **broken)
    assert p.returncode != 0, p.stdout + p.stderr
