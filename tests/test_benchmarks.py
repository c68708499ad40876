"""The benchmark command runs (on tiny budgets); its speed is never asserted here."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_benchmark_command_runs_quick(tmp_path):
    out, js = tmp_path / "perf.md", tmp_path / "perf.json"
    res = subprocess.run(
        [sys.executable, "-m", "benchmarks", "--quick", "--out", str(out), "--json", str(js)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr
    data = json.loads(js.read_text())
    for key in (
        "floor",
        "per_iteration",
        "stages",
        "tree_scaling",
        "memory",
        "table_rows",
        "targets",
    ):
        assert key in data
    assert data["floor"]["floor_us"] > 0
    assert all(r["success"] for r in data["per_iteration"]["runs"])
    text = out.read_text()
    assert "## Targets" in text and "floor" in text
