"""Campaigns: the spec, the two backends agreeing row for row, resuming, retries, the CLI.

Every cluster here is a LocalCluster bound to 127.0.0.1; nothing contacts another address.
Runs are tiny (symmetric, 6 features, 150 iterations: about 0.1 s each).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import interrupt_when
from reactionless.campaign import (
    TIMING_COLUMNS,
    ResultsFile,
    columns,
    load_spec,
    parse_spec,
    read_rows,
    run_campaign,
    run_key,
    run_one,
)
from reactionless.cli import main
from reactionless.errors import CampaignError, ReactionlessError
from reactionless.planner import REJECTION_CAUSES
from reactionless.scenario import scenario_text

TINY = """
name = "tiny"
scenarios = ["symmetric"]
features = 6
seeds = {start = 0, count = 3}
[options]
max_iterations = 150
[grid]
alpha_deg = [30, 60]
"""


def write_spec(folder: Path, text: str = TINY, name: str = "tiny.toml") -> Path:
    p = folder / name
    p.write_text(text)
    return p


def rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def without_timing(rs: list[dict[str, str]]) -> dict[str, dict[str, str]]:
    return {r["run_key"]: {k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rs}


# -- workers used by the tests (top level: picklable into spawned processes) ---------------------
def dies_once_for_seed_1(**kw):
    """Kills its process the first time it runs seed 1 (a marker file remembers)."""
    marker = (
        Path(os.environ["CAMPAIGN_TEST_DIR"]) / f"died-{kw['seed']}-{kw['options']['alpha_deg']}"
    )
    if kw["seed"] == 1 and not marker.exists():
        marker.write_text("x")
        os._exit(3)
    return run_one(**kw)


def always_dies_for_seed_1(**kw):
    if kw["seed"] == 1:
        os._exit(3)
    return run_one(**kw)


def reports_blas_threads(**kw):
    seen = ",".join(os.environ.get(v, "-") for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"))
    return dataclasses.replace(run_one(**kw), reason=f"threads {seen}")


# -- the spec -------------------------------------------------------------------------------------
def test_spec_expands_scenarios_features_grid_and_seeds(tmp_path):
    spec = load_spec(
        write_spec(
            tmp_path,
            """
scenarios = ["symmetric", {name = "moderately-unsymmetric", features = [6, 10]}]
seeds = [4, 2]
[options]
max_iterations = 150
[grid]
alpha_deg = [30, 60.0]
feature_update = ["measured", "integrated"]
""",
        )
    )
    assert spec.name == "tiny"
    assert len(spec.runs) == 3 * 2 * 2 * 2
    assert len({r.key for r in spec.runs}) == len(spec.runs)
    assert {(r.scenario, r.features) for r in spec.runs} == {
        ("symmetric", 6),
        ("moderately-unsymmetric", 6),
        ("moderately-unsymmetric", 10),
    }
    first = spec.runs[0]
    assert first.seed == 4 and first.options["alpha_deg"] == 30.0  # ints become floats
    assert first.options["max_iterations"] == 150
    assert dict(first.group) == {"alpha_deg": 30.0, "feature_update": "measured"}
    # the key is stable: the same inputs give the same digest, an int or a float alike
    assert run_key("symmetric", 6, 0, {"alpha_deg": 60.0}) == "2613934c7faf8ddb"
    again = load_spec(tmp_path / "tiny.toml")
    assert [r.key for r in again.runs] == [r.key for r in spec.runs]


def test_max_seeds_keeps_an_experiments_first_seeds_and_the_same_run_keys():
    data = {
        "scenarios": ["symmetric"],
        "features": 6,
        "seeds": {"start": 0, "count": 6},
        "experiments": [{"name": "all"}, {"name": "few", "max_seeds": 2}],
    }
    spec = parse_spec(data, "spec.toml")
    assert [r.seed for r in spec.runs if r.experiment == "all"] == list(range(6))
    assert [r.seed for r in spec.runs if r.experiment == "few"] == [0, 1]
    # capping changes which runs exist, not their keys: a resumed run keeps its rows
    uncapped = parse_spec(data | {"experiments": [{"name": "few"}]}, "spec.toml")
    keys = {r.key for r in uncapped.runs}
    assert {r.key for r in spec.runs if r.experiment == "few"} <= keys
    for bad in (0, 1.5, "2"):
        with pytest.raises(CampaignError, match=r"max_seeds: expected an integer >= 1"):
            parse_spec(data | {"experiments": [{"name": "x", "max_seeds": bad}]}, "spec.toml")


def test_scenario_paths_are_relative_to_the_spec(tmp_path):
    text, _, _ = scenario_text("symmetric")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "mine.toml").write_text(text)
    spec = parse_spec({"scenarios": ["sub/mine.toml"], "seeds": [0]}, "spec.toml", folder=tmp_path)
    (run,) = spec.runs
    assert run.scenario == "sub/mine.toml"
    assert run.source == str((tmp_path / "sub" / "mine.toml").resolve())


BAD_SPECS = [
    ("seeds = [0]", "scenarios", "missing key"),
    ('scenarios = ["symmetric"]', "seeds", "missing key"),
    ('scenarios = ["symmetric"]\nseeds = [0]\nseed = 3', "seed", "did you mean 'seeds'"),
    ("scenarios = []\nseeds = [0]", "scenarios", "non-empty list"),
    ('scenarios = ["symetric"]\nseeds = [0]', "scenarios[0].name", "did you mean 'symmetric'"),
    ('scenarios = [{name = "symmetric", features = 7}]\nseeds = [0]', "features", "6 or 10"),
    ('scenarios = [{name = "symmetric", feature = 6}]\nseeds = [0]', "scenarios[0].feature", ""),
    ('scenarios = ["symmetric", "symmetric"]\nseeds = [0]', "scenarios[1]", "repeats"),
    ('scenarios = ["symmetric"]\nseeds = {start = 0, count = 0}', "seeds.count", ">= 1"),
    ('scenarios = ["symmetric"]\nseeds = {begin = 0, count = 2}', "seeds.begin", "expected one of"),
    ('scenarios = ["symmetric"]\nseeds = [0, -1]', "seeds[1]", ">= 0"),
    ('scenarios = ["symmetric"]\nseeds = [0, 0]', "seeds[1]", "duplicate"),
    ('scenarios = ["symmetric"]\nseeds = "all"', "seeds", "list"),
    (
        'scenarios = ["symmetric"]\nseeds = [0]\n[grid]\nalfa_deg = [1]',
        "grid.alfa_deg",
        "alpha_deg",
    ),
    ('scenarios = ["symmetric"]\nseeds = [0]\n[grid]\nalpha_deg = 30', "grid.alpha_deg", "list"),
    ('scenarios = ["symmetric"]\nseeds = [0]\n[grid]\nalpha_deg = []', "grid.alpha_deg", "list"),
    (
        'scenarios = ["symmetric"]\nseeds = [0]\n[grid]\nalpha_deg = [30, 200]',
        "grid.alpha_deg[1]",
        "alpha <= 180",
    ),
    (
        'scenarios = ["symmetric"]\nseeds = [0]\n[grid]\ngain = [1, 1.0]',
        "grid.gain[1]",
        "duplicate",
    ),
    (
        'scenarios = ["symmetric"]\nseeds = [0]\n[options]\ngain = 1\n[grid]\ngain = [2]',
        "grid.gain",
        "[options]",
    ),
    ('scenarios = ["symmetric"]\nseeds = [0]\n[options]\ndt = -1', "options.dt", "> 0"),
    ('scenarios = ["symmetric"]\nseeds = [0]\nretries = -1', "retries", "integer"),
    ('scenarios = ["symmetric"]\nseeds = [0]\nverify = "yes"', "verify", "true or false"),
    ('scenarios = ["symmetric"\nseeds = [0]', "not valid TOML", ""),
    (
        'scenarios = ["symmetric"]\nseeds = [0]\n[flight]\nnoise = 0.5',
        "flight",
        "only an experiment of kind 'execute'",
    ),
    (
        'scenarios = ["symmetric"]\nseeds = [0]\nkind = "execute"\n[flight]\nwind = 1',
        "flight",
        "wind",
    ),
    (
        'scenarios = ["symmetric"]\nseeds = [0]\nkind = "execute"\n[flight]\nmass = 2.0',
        "flight",
        "[0, 1)",
    ),
    (
        'scenarios = ["symmetric"]\nseeds = [0]\nkind = "execute"\n[flight]\n'
        'engine = "kinematic"\nmass = 0.1',
        "flight.engine",
        "mujoco",
    ),
]


@pytest.mark.parametrize(("text", "key", "words"), BAD_SPECS, ids=[b[1] for b in BAD_SPECS])
def test_spec_errors_are_one_line_and_name_the_key(tmp_path, text, key, words):
    path = write_spec(tmp_path, text, "bad.toml")
    with pytest.raises(CampaignError) as err:
        load_spec(path)
    msg = str(err.value)
    assert isinstance(err.value, ReactionlessError)
    assert "\n" not in msg and msg.startswith(f"{path}: ")
    assert key in msg and words in msg


def test_execute_experiments_merge_their_flight_over_the_top_level_one(tmp_path):
    text = (
        'scenarios = ["symmetric-physical"]\nseeds = {start = 0, count = 2}\nkind = "execute"\n'
        "[flight]\nnoise = 0.5\nmass = 0.1\n"
        '[[experiments]]\nname = "open"\n'
        '[[experiments]]\nname = "closed"\nflight = { closed_loop = true }\n'
    )
    spec = load_spec(write_spec(tmp_path, text, "mc.toml"))
    assert [r.experiment for r in spec.runs] == ["open", "open", "closed", "closed"]
    flights = [dict(r.flight) for r in spec.runs]
    assert all(f["noise"] == 0.5 and f["mass"] == 0.1 and f["plan_seed"] == 0 for f in flights)
    assert [f["closed_loop"] for f in flights] == [False, False, True, True]
    assert len({r.key for r in spec.runs}) == 4
    # the flight is part of the run's key: a changed [flight] is a new run, not resumed
    louder = load_spec(write_spec(tmp_path, text.replace("noise = 0.5", "noise = 1.0"), "mc2.toml"))
    assert not {r.key for r in spec.runs} & {r.key for r in louder.runs}
    assert spec.runs[0].worker_kwargs(False)["flight"] == flights[0]


def test_missing_spec_and_unwritable_out(tmp_path, capsys):
    with pytest.raises(CampaignError, match="no such campaign spec"):
        load_spec(tmp_path / "nope.toml")
    spec = load_spec(write_spec(tmp_path))
    with pytest.raises(CampaignError, match="does not exist"):
        run_campaign(spec, tmp_path / "no" / "r.csv")
    with pytest.raises(CampaignError, match="CSV"):
        run_campaign(spec, tmp_path / "r.parquet")
    (tmp_path / "other.csv").write_text("a,b\n1,2\n")
    with pytest.raises(CampaignError, match="missing columns run_key"):
        run_campaign(spec, tmp_path / "other.csv")
    held = ResultsFile(tmp_path / "held.csv", columns())
    try:
        with pytest.raises(CampaignError, match="another campaign is writing"):
            run_campaign(spec, tmp_path / "held.csv")
    finally:
        held.close()
    assert main(["campaign", str(tmp_path / "nope.toml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no such campaign spec" in err


# -- backends -------------------------------------------------------------------------------------
def test_local_cluster_gives_the_rows_of_local_processes(tmp_path):
    from distributed import LocalCluster

    spec = load_spec(write_spec(tmp_path))
    local = run_campaign(spec, tmp_path / "local.csv", workers=2)
    assert local.completed == 6 and local.exit_code == 0
    with LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        host="127.0.0.1",
        dashboard_address=None,
        processes=True,
    ) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        dask = run_campaign(
            spec,
            tmp_path / "dask.csv",
            scheduler=cluster.scheduler_address,
            worker=reports_blas_threads,
        )
    assert dask.completed == 6 and dask.exit_code == 0
    a, b = rows(tmp_path / "local.csv"), rows(tmp_path / "dask.csv")
    assert list(a[0]) == columns(spec.cameras) == list(b[0])
    assert {r["reason"] for r in b} == {"threads 1,1"}  # one BLAS thread per worker
    for r in b:
        r["reason"] = next(x["reason"] for x in a if x["run_key"] == r["run_key"])
    assert without_timing(a) == without_timing(b)
    assert {r.key for r in spec.runs} == set(without_timing(a))
    r0 = a[0]
    assert r0["status"] == "failure" and r0["solved"] == "False" and r0["verified"] == "False"
    assert (
        1 < int(r0["nodes"]) == int(r0["graph_states"]) <= 151 and r0["time"] == r0["wall_time_s"]
    )
    assert r0["opt_max_iterations"] == "150" and r0["opt_alpha_deg"] in ("30.0", "60.0")
    assert "final_error" in r0["verify_failures"]
    g = local.to_dict()
    assert g["runs_total"] == 6 and g["success_rate"] == 0.0
    assert [x["options"] for x in g["groups"]] == [{"alpha_deg": 30.0}, {"alpha_deg": 60.0}]
    assert all(x["runs"] == 3 and 1 < x["median_nodes"] <= 151 for x in g["groups"])


def test_a_solved_run_is_verified_and_its_row_survives_the_csv(tmp_path):
    row = run_one("symmetric", 6, 0, {"max_iterations": 3000})
    assert row.status == "success" and row.verified is True and row.solved is True
    assert row.verify_failures == "" and row.nodes == row.graph_states > 1
    assert row.total_base_reaction_rad < 1e-10
    assert [c.name for c in row.cameras] == ["cam1", "cam2"]
    # at the radius (before settling) and after settling: settling shrinks error and rates
    assert row.nodes_before_settling == row.nodes - row.settle_steps < row.nodes
    for c in row.cameras:
        assert c.final_feature_error_px < c.feature_error_px_at_radius <= 1.0  # the radius
        assert c.final_joint_velocity_norm < c.joint_velocity_norm_at_radius
        assert c.executed_final_feature_error_px == pytest.approx(c.final_feature_error_px, abs=0.1)
    assert dict(row.rejections).keys() == set(REJECTION_CAUSES)
    # the typed row, written and read back, is the same row
    out = tmp_path / "r.csv"
    store = ResultsFile(out, columns(["cam1", "cam2"]))
    store.write(row)
    store.close()
    (back,) = read_rows(out)
    assert back == row
    assert list(row.to_record()) == columns(["cam1", "cam2"])


def test_a_bad_run_is_an_error_row_not_a_crash(tmp_path):
    row = run_one("symmetric", 6, 0, {"alpha_deg": 500.0})
    assert row.status == "error" and row.solved is False and row.nodes is None
    assert "OptionsError" in row.reason and "alpha_deg" in row.reason
    out = tmp_path / "r.csv"
    store = ResultsFile(out, columns())
    store.write(dataclasses.replace(row, run_key="k"))
    store.close()
    rec = rows(out)[0]
    assert rec["nodes"] == "" and rec["final_feature_error_px_cam1"] == ""
    assert read_rows(out)[0].nodes is None


def test_a_fresh_results_file_forgets_earlier_rows_and_profiles(tmp_path):
    out = tmp_path / "r.csv"
    row = run_one("symmetric", 6, 0, {"alpha_deg": 500.0})  # an error row: instant
    store = ResultsFile(out, columns())
    store.write(dataclasses.replace(row, run_key="a", profile={"time": [0.0]}))
    store.close()
    assert (tmp_path / "r.profiles" / "a.json").exists()
    kept = ResultsFile(out, columns())
    assert set(kept.existing) == {"a"}
    kept.close()
    fresh = ResultsFile(out, columns(), fresh=True)
    assert fresh.existing == {}
    fresh.close()
    assert read_rows(out) == [] and not list((tmp_path / "r.profiles").glob("*.json"))


def test_rows_export_to_parquet_with_their_types(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    from reactionless.campaign import to_parquet

    out = tmp_path / "r.csv"
    store = ResultsFile(out, columns())
    good = run_one("symmetric", 6, 0, {"max_iterations": 40})
    bad = run_one("symmetric", 6, 1, {"alpha_deg": 500.0})
    store.write(good)
    store.write(dataclasses.replace(bad, run_key="bad"))
    store.close()
    table = pq.read_table(to_parquet(out, tmp_path / "r.parquet"))
    assert table.column_names == columns(["cam1", "cam2"])
    d = table.to_pydict()
    assert d["run_key"] == [good.run_key, "bad"] and d["solved"] == [False, False]
    assert d["nodes"] == [good.nodes, None]  # an error row's figures are nulls
    assert d["final_feature_error_px_cam2"][0] == good.camera("cam2").final_feature_error_px
    assert d["opt_max_iterations"] == [40, None]


def test_columns_are_named_by_camera_for_any_number_of_cameras(tmp_path):
    """Per-camera (and per-arm) columns carry the scenario's camera names."""
    text, _, _ = scenario_text("symmetric")
    text = text.replace('name = "cam1"', 'name = "left"').replace('name = "cam2"', 'name = "right"')
    (tmp_path / "lr.toml").write_text(text)
    spec = parse_spec(
        {"scenarios": ["symmetric", "lr.toml"], "seeds": [0], "options": {"max_iterations": 5}},
        folder=tmp_path,
    )
    assert spec.cameras == ("cam1", "cam2", "left", "right")
    cols = columns(spec.cameras)
    for cam in spec.cameras:
        for fig in ("final_feature_error_px", "joint_velocity_norm_at_radius"):
            assert f"{fig}_{cam}" in cols
    rep = run_campaign(spec, tmp_path / "r.csv", workers=1)
    assert rep.completed == 2
    by = {r["scenario"]: r for r in rows(tmp_path / "r.csv")}
    assert by["lr.toml"]["final_feature_error_px_left"] != ""
    assert by["lr.toml"]["final_feature_error_px_cam1"] == ""
    assert by["symmetric"]["final_feature_error_px_left"] == ""
    assert not math.isnan(float(by["symmetric"]["final_joint_velocity_norm_cam2"]))


EXPERIMENTS = """
name = "exp"
scenarios = ["symmetric"]
features = 6
seeds = {start = 0, count = 2}
[options]
max_iterations = 50
[[experiments]]
name = "base"
[[experiments]]
name = "no_dc"
options = { direction_criterion = false }
[[experiments]]
name = "servo"
kind = "direct"
seeds = [0]
scenarios = [{ name = "edge-of-view", features = 6 }]
profiles = true
tags = ["extra"]
"""


def test_experiments_inherit_the_top_level_and_get_their_own_keys(tmp_path):
    spec = load_spec(write_spec(tmp_path, EXPERIMENTS))
    assert spec.experiments == ("base", "no_dc", "servo")
    by = {}
    for r in spec.runs:
        by.setdefault(r.experiment, []).append(r)
    assert [r.seed for r in by["base"]] == [0, 1] == [r.seed for r in by["no_dc"]]
    assert all(r.options["max_iterations"] == 50 for r in spec.runs)  # inherited [options]
    assert by["base"][0].options["direction_criterion"] is True
    assert by["no_dc"][0].options["direction_criterion"] is False
    (servo,) = by["servo"]
    assert servo.kind == "direct" and servo.scenario == "edge-of-view" and servo.profile
    assert servo.tags == ("extra",) and by["base"][0].tags == ()
    # the kind and the experiment are in the key; a plain spec's keys do not change
    assert len({r.key for r in spec.runs}) == len(spec.runs) == 5
    plain = by["base"][0]
    assert plain.key == run_key("symmetric", 6, 0, plain.options, "rrt", "base")
    assert plain.key != run_key("symmetric", 6, 0, plain.options)
    assert run_key("symmetric", 6, 0, plain.options, "direct") != run_key(
        "symmetric", 6, 0, plain.options
    )
    # --seeds replaces the top-level seeds only
    again = load_spec(tmp_path / "tiny.toml", seeds=3)
    assert sorted({r.seed for r in again.runs if r.experiment == "base"}) == [0, 1, 2]
    assert [r.seed for r in again.runs if r.experiment == "servo"] == [0]


@pytest.mark.parametrize(
    ("edit", "key", "words"),
    [
        (('kind = "direct"', 'kind = "servo"'), "experiments[2].kind", "rrt, direct"),
        (('name = "no_dc"', 'name = "base"'), "experiments[1].name", "duplicate"),
        (("profiles = true", "profiles = 1"), "experiments[2].profiles", "true or false"),
        (('tags = ["extra"]', "tags = 3"), "experiments[2].tags", "list of strings"),
        (('tags = ["extra"]', "tag = []"), "experiments[2].tag", "did you mean 'tags'"),
        (
            ("direction_criterion = false", "direction_criterio = false"),
            "experiments[1].options.direction_criterio",
            "did you mean",
        ),
    ],
)
def test_experiment_errors_name_the_experiment(tmp_path, edit, key, words):
    path = write_spec(tmp_path, EXPERIMENTS.replace(*edit), "bad.toml")
    with pytest.raises(CampaignError) as err:
        load_spec(path)
    msg = str(err.value)
    assert "\n" not in msg and f"{path}: {key}: " in msg and words in msg


def test_a_direct_run_and_its_profile(tmp_path):
    spec = load_spec(write_spec(tmp_path, EXPERIMENTS))
    servo = spec.subset(lambda r: r.experiment == "servo")
    out = tmp_path / "r.csv"
    assert run_campaign(servo, out, workers=1).completed == 1
    (row,) = read_rows(out)
    assert row.kind == "direct" and row.experiment == "servo" and row.status == "failure"
    assert "field of view" in row.reason and row.iterations is not None
    from reactionless.campaign import read_profile

    prof = read_profile(out, row.run_key)
    assert prof is not None and prof["cameras"] == ["cam1", "cam2"]
    assert len(prof["time"]) == row.path_nodes == len(prof["corners_px"])


# -- resuming -------------------------------------------------------------------------------------
def test_interrupted_campaign_resumes_without_duplicates(tmp_path):
    out = tmp_path / "r.csv"
    # a subset first (seed 0 only), then half of the rest, then all
    sub = load_spec(write_spec(tmp_path, TINY.replace("count = 3", "count = 1"), "sub.toml"))
    assert run_campaign(sub, out, workers=2).completed == 2
    spec = load_spec(write_spec(tmp_path))
    first = run_campaign(spec, out, workers=2, max_runs=2)
    assert (first.done_before, first.completed, first.remaining) == (2, 2, 2)
    before = rows(out)
    assert len(before) == 4
    # the driver was killed mid-row: the cut line is dropped and its run done again
    with open(out, "a") as f:
        f.write(before[-1]["run_key"][:8] + "zz,symmetric,6,")
    second = run_campaign(spec, out, backend="dask", workers=2)
    assert second.dropped_partial_row and second.done_before == 4 and second.completed == 2
    after = rows(out)
    assert after[:4] == before  # finished rows are never rewritten
    keys = [r["run_key"] for r in after]
    assert len(keys) == len(set(keys)) == 6 and set(keys) == {r.key for r in spec.runs}
    third = run_campaign(spec, out, workers=2)
    assert third.completed == 0 and third.remaining == 0 and len(rows(out)) == 6
    assert [g["runs"] for g in third.groups] == [3, 3]


def test_dead_worker_is_retried_and_never_duplicated(tmp_path, monkeypatch):
    monkeypatch.setenv("CAMPAIGN_TEST_DIR", str(tmp_path))
    spec = load_spec(write_spec(tmp_path))
    rep = run_campaign(spec, tmp_path / "r.csv", workers=2, worker=dies_once_for_seed_1)
    assert rep.exit_code == 0 and not rep.lost and rep.completed == 6
    assert len(list(tmp_path.glob("died-*"))) == 2  # seed 1 died once per alpha, then ran
    keys = [r["run_key"] for r in rows(tmp_path / "r.csv")]
    assert len(keys) == len(set(keys)) == 6


def test_a_run_that_always_kills_its_worker_is_lost_not_written(tmp_path):
    spec = load_spec(
        write_spec(tmp_path, "retries = 1\n" + TINY.replace("[grid]\nalpha_deg = [30, 60]", ""))
    )
    rep = run_campaign(spec, tmp_path / "r.csv", workers=2, worker=always_dies_for_seed_1)
    assert rep.exit_code == 1 and rep.completed == 2
    (lost,) = rep.lost
    assert lost["seed"] == 1 and lost["attempts"] == 2 and "terminated" in lost["error"]
    assert sorted(r["seed"] for r in rows(tmp_path / "r.csv")) == ["0", "2"]


# -- the command ----------------------------------------------------------------------------------
def test_cli_prints_one_json_summary(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    spec = write_spec(tmp_path)
    assert main(["campaign", str(spec), "--out", "r.csv", "--json", "--workers", "2"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1
    summary = json.loads(out)
    assert summary["runs_total"] == summary["runs_completed"] == 6
    assert summary["runs_lost"] == 0 and summary["interrupted"] is False
    assert {g["options"]["alpha_deg"] for g in summary["groups"]} == {30.0, 60.0}
    assert len(rows(tmp_path / "r.csv")) == 6
    # the human table, resumed: nothing left to do; default --out is the spec's name
    assert main(["campaign", str(spec)]) == 0
    text = capsys.readouterr().out
    assert "6 now" in text and "alpha_deg" in text and "median nodes" in text
    assert (tmp_path / "tiny.csv").exists()
    assert (
        main(
            [
                "campaign",
                str(spec),
                "--out",
                "r.csv",
                "--scheduler",
                "tcp://127.0.0.1:1",
                "--workers",
                "2",
            ]
        )
        == 2
    )


def test_sigint_keeps_finished_rows_and_exits_130(tmp_path):
    text = TINY.replace("max_iterations = 150", "max_iterations = 3000")
    spec = write_spec(tmp_path, text.replace("count = 3", "count = 20"))
    out = tmp_path / "r.csv"
    proc = subprocess.Popen(
        [sys.executable, "-m", "reactionless.cli", "campaign", str(spec), "--out", str(out)]
        + ["--workers", "2", "--quiet"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=os.environ | {"PYTHONWARNINGS": "ignore"},
    )
    # 40 runs of ~1 s each (far longer on a loaded machine) are left: exiting well within the
    # timeout, with rows missing, means the workers were stopped, not waited for
    interrupt_when(proc, lambda: out.exists() and len(rows(out)) >= 1, "first row")
    done = rows(out)
    assert 1 <= len(done) < 40
    keys = [r["run_key"] for r in done]
    assert len(keys) == len(set(keys))
