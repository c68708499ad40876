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
        timeout=1800,  # generous: the quick run plans five Table II rows (minutes when loaded)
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
        "default_preset",
        "startup",
        "targets",
    ):
        assert key in data
    assert data["floor"]["floor_us"] > 0
    assert all(r["success"] for r in data["per_iteration"]["runs"])
    assert all(r["law_evaluations"] >= r["iterations"] for r in data["per_iteration"]["runs"])
    assert all(r["success"] for r in data["default_preset"]["runs"])
    assert data["startup"]["median_s"] > 0
    bounds = {t["target"].split(" (")[0]: t["bound"] for t in data["targets"]}
    assert bounds["planner time per law evaluation / floor"] == "<= 1.0x"
    hard = [t for t in data["targets"] if t["target"].startswith("hard suite")]
    assert hard and hard[0]["met"] is None  # not measured in a quick run
    text = out.read_text()
    assert "## Targets" in text and "floor" in text


def test_benchmark_ratio_alone_runs_quick(tmp_path):
    """``--ratio``: the floor and the symmetric 6-feature plan only, the ratio printed."""
    js = tmp_path / "ratio.json"
    res = subprocess.run(
        [sys.executable, "-m", "benchmarks", "--ratio", "--quick", "--json", str(js)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert res.returncode == 0, res.stderr
    data = json.loads(js.read_text())
    f, p = data["floor"], data["per_iteration"]
    assert data["ratio"] == p["per_evaluation_us_median"] / f["floor_us"] > 0
    assert all(r["success"] for r in p["runs"]) and len(p["runs"]) == 1
    assert f"{data['ratio']:.2f}x" in res.stdout
