"""Results for other tools: a campaign's OMPL benchmark logs turn into a Planner Arena database
with OMPL's own ``ompl_benchmark_statistics.py`` (the runs, planners and values of the rows),
the log writer needs no ``ompl``, and Parquet without pyarrow is a one-line error."""

from __future__ import annotations

import importlib.util
import os
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import run_cli
from reactionless.campaign import read_rows
from reactionless.errors import CampaignError

SPEC = """
name = "tiny"
scenarios = ["symmetric"]
features = 6
seeds = [0, 1]
verify = false
options = { max_iterations = 8, time_limit = inf }
grid = { alpha_deg = [30, 60] }
"""


def shipped_statistics_script() -> Path:
    spec = importlib.util.find_spec("ompl")
    if spec is None or not spec.submodule_search_locations:
        pytest.skip("ompl (the [peers] extra) is not installed")
    return Path(list(spec.submodule_search_locations)[0]) / "ompl_benchmark_statistics.py"


def test_a_campaigns_ompl_log_becomes_a_planner_arena_database(tmp_path):
    script = shipped_statistics_script()
    (tmp_path / "tiny.toml").write_text(SPEC)
    res = run_cli(
        "campaign", str(tmp_path / "tiny.toml"), "--out", str(tmp_path / "r.csv"), timeout=600
    )
    assert res.returncode == 0, res.stderr
    log = tmp_path / "r.ompl" / "symmetric-6.log"
    assert f"wrote {log}" in res.stdout
    rows = read_rows(tmp_path / "r.csv")
    assert len(rows) == 4
    db = tmp_path / "arena.db"
    st = subprocess.run(
        [sys.executable, str(script), str(log), "-d", str(db)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert st.returncode == 0, st.stderr
    con = sqlite3.connect(db)
    con.row_factory = sqlite3.Row
    (exp,) = con.execute("SELECT * FROM experiments").fetchall()
    assert exp["name"] == "tiny_symmetric-6" and exp["runcount"] == 2
    assert exp["version"].startswith("reactionless ")
    planners = {r["id"]: r for r in con.execute("SELECT * FROM plannerConfigs")}
    assert sorted(p["name"] for p in planners.values()) == [
        "rrt alpha_deg=30.0",
        "rrt alpha_deg=60.0",
    ]
    assert all("max_iterations = 8" in p["settings"] for p in planners.values())
    runs = con.execute("SELECT * FROM runs").fetchall()
    assert len(runs) == len(rows)
    for pid in planners:  # each planner's runs are its two seeds, each with its own values
        assert sorted(r["seed"] for r in runs if r["plannerid"] == pid) == [0, 1]
    by = {(r.option_dict["alpha_deg"], r.seed): r for r in rows}
    for run in runs:
        alpha = float(planners[run["plannerid"]]["name"].split("=")[1])
        row = by[(alpha, run["seed"])]
        assert run["time"] == pytest.approx(row.time, rel=1e-12)
        assert bool(run["solved"]) is row.solved
        assert run["graph_states"] == row.graph_states and run["iterations"] == row.iterations
        assert run["best_distance"] == pytest.approx(row.best_distance, rel=1e-12)
        assert run["final_feature_error_px_cam2"] == pytest.approx(
            row.camera("cam2").final_feature_error_px, rel=1e-12
        )
        assert run["status"] == 2  # the enum's index of "failure" (8 iterations)
        assert run["verified"] is None  # verify = false: an empty cell is NULL
    status = con.execute("SELECT description FROM enums WHERE name = 'status' ORDER BY value")
    assert [r[0] for r in status][:3] == ["success", "unsettled", "failure"]


def test_the_log_writer_needs_no_ompl(tmp_path):
    (tmp_path / "tiny.toml").write_text(SPEC.replace("[0, 1]", "[0]"))
    res = run_cli(
        "campaign", str(tmp_path / "tiny.toml"), "--out", str(tmp_path / "r.csv"), timeout=600
    )
    assert res.returncode == 0, res.stderr
    code = (
        "import sys; sys.modules['ompl'] = None; "
        "from reactionless.campaign.export import to_ompl_logs; "
        f"print(to_ompl_logs({str(tmp_path / 'r.csv')!r}, {str(tmp_path / 'logs')!r})[0])"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=os.environ
    )
    assert out.returncode == 0, out.stderr
    text = Path(out.stdout.strip()).read_text()
    assert text.count("\n.\n") == 2 and "2 planners" in text and "graph states INTEGER" in text


def test_parquet_without_pyarrow_is_one_line(tmp_path, monkeypatch):
    from reactionless.campaign import to_parquet

    monkeypatch.setitem(sys.modules, "pyarrow", None)
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    with pytest.raises(CampaignError) as err:
        to_parquet(tmp_path / "r.csv", tmp_path / "r.parquet")
    assert str(err.value) == "Parquet needs pyarrow: pip install 'reactionless[parquet]'"
