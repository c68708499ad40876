"""Issue 10 item 4: the ``hard`` reproduction suite (campaigns/hard.toml) on the campaign
harness: its experiments and rows, the spec's ``preset`` key, the report's direct-servo outcome
and ablation table, the generated part of a hand-written page, and one scenario end to end."""

from __future__ import annotations

import json

import pytest

from reactionless.campaign import RunRow, parse_spec, read_rows
from reactionless.cli import main
from reactionless.errors import CampaignError
from reactionless.planner.options import PRESETS
from reactionless.reproduce import EXTRA, load_suite, suite_rows
from reactionless.reproduce_hard import ABLATIONS
from reactionless.reproduce_report import BEGIN, END, ReportContext, Rows, markdown, summarize
from reactionless.scenario import builtin_scenarios

CHANGES = {
    "max_joint_rate",
    "connect_steps",
    "mu_climb",
    "climb_profile",
    "climb_slope",
    "growth_exponent",
    "settle_gain",
    "settle_brake",
    "mu_drop_limit",
    "mu_drop_regrowth",
    "climb_wall_band",
    "climb_wall_ramp",
    "connect_repeat_radius",
    "connect_stall",
    "connect_handover",
    "settle_retries",
    "drift_refine_order",
    "drift_step_share",
    "gain",
}


def _opts(spec, exp, scenario="hard/roll30-one"):
    return next(r.options for r in spec.runs if r.experiment == exp and r.scenario == scenario)


def test_hard_suite_runs_every_hard_scenario_with_its_experiments():
    spec = load_suite("hard", seeds=3)
    hard = builtin_scenarios("hard")
    # 15 goals with the paper's 10 features, the same 15 with the orientation set (8)
    assert len(hard) == 30
    assert suite_rows(spec) == [
        (n, 8 if n.endswith("-orientation") else 10) for n in _spec_order(spec)
    ]
    assert sorted(n for n, _ in suite_rows(spec)) == hard
    by_exp = {e: [r for r in spec.runs if r.experiment == e] for e in spec.experiments}
    assert len(by_exp["planner"]) == 30 * 3 and len(by_exp["paper"]) == 30
    assert {r.seed for r in by_exp["direct"]} == {0} and len(by_exp["direct"]) == 30
    assert all(r.kind == "direct" for r in by_exp["direct"] + by_exp["direct_paper"])
    planner = _opts(spec, "planner")
    # the planner: each scenario's own options, the default preset
    assert planner["preset"] == "default"
    assert {k: planner[k] for k in PRESETS["default"]} == PRESETS["default"]
    # the paper preset: none of the hard-goal methods, the paper's gain
    paper = _opts(spec, "paper")
    assert paper["preset"] == "paper" and paper["gain"] == 0.4
    assert paper["max_joint_rate"] == 0 and paper["connect_steps"] == 0 and paper["mu_climb"] == 0
    # one ablation per change, each differing from the planner in that change only (and budget)
    ablations = [e for e in spec.experiments if EXTRA in by_exp[e][0].tags and e != "direct_paper"]
    assert len(ablations) == len(CHANGES)
    removed = set()
    for e in ablations:
        sc = by_exp[e][0].scenario  # each ablation runs on the goals where its change acts
        o = _opts(spec, e, sc)
        diff = {k for k in o if o[k] != _opts(spec, "planner", sc)[k]}
        diff -= {"max_iterations"}
        assert len(diff) == 1, (e, diff)
        removed |= diff
    assert removed == CHANGES
    # every ablation has its column in the report's table (reproduce_hard.ABLATIONS)
    assert {e for e, _ in ABLATIONS} == {*ablations, "planner", "paper"}
    assert EXTRA not in by_exp["planner"][0].tags and EXTRA not in by_exp["paper"][0].tags


def test_the_harness_loads_a_row_with_its_files_own_features():
    """An orientation-set row has 8 features (per-camera lists): the worker loads the file as
    written; a 6/10 row of a count file still overrides the count."""
    from reactionless.campaign.worker import _scenario

    sc = _scenario("hard/roll15-one-orientation", 8)
    assert sc.n_features == 8 and sc.system().feature_names[3] == "cam1.alpha"
    assert _scenario("symmetric", 10).n_features == 10
    assert _scenario("symmetric", 6).n_features == 6


def _spec_order(spec):
    out = []
    for r in spec.runs:
        if r.experiment == "planner" and r.scenario not in out:
            out.append(r.scenario)
    return out


def test_experiment_preset_replaces_the_scenarios_preset_values():
    base = {"name": "p", "seeds": [0], "scenarios": ["hard/roll15-one"]}
    exps = [
        {"name": "own"},
        {"name": "paper", "preset": "paper"},
        {"name": "paper_fast", "preset": "paper", "options": {"gain": 2.0}},
    ]
    spec = parse_spec(base | {"experiments": exps})
    own, paper, fast = (r.options for r in spec.runs)
    assert own["gain"] == 1.0 and own["connect_steps"] == 500 and own["preset"] == "default"
    assert paper["gain"] == 0.4 and paper["connect_steps"] == 0 and paper["preset"] == "paper"
    assert fast["gain"] == 2.0 and fast["max_joint_rate"] == 0  # [options] over the preset
    with pytest.raises(CampaignError, match="preset: expected one of"):
        parse_spec(base | {"preset": "fastest"})


def _row(experiment, seed, solved=True, status="success", reason="", iterations=60):
    return RunRow(
        run_key=f"{experiment}-{seed}",
        experiment=experiment,
        kind="direct" if experiment.startswith("direct") else "rrt",
        scenario="hard/roll30-one",
        features=10,
        seed=seed,
        status=status,
        reason=reason,
        solved=solved,
        iterations=iterations,
        verify_failures="" if solved else "drift",
        best_distance=87.7,
        min_mu=1.85e5,
        wall_time_s=1.0,
    )


def test_hard_report_gives_the_direct_outcome_and_the_ablations():
    from reactionless.reproduce_hard import SECTIONS, TITLE, passed

    fov = "field of view constraint violated at t = 0.20 s"
    rows = [
        _row("direct", 0, solved=False, status="failure", reason=fov),
        _row("direct_paper", 0, solved=False, reason="converged at t = 9.70 s"),
        *(_row("planner", s, iterations=60 + s) for s in range(3)),
        _row("planner", 3, solved=False, status="failure", iterations=5000),
        _row("no_filter", 0, solved=False, status="failure", iterations=1500),
        _row("no_filter", 1, iterations=1200),
    ]
    summary = summarize(SECTIONS, Rows(rows, lambda key: None))
    (r,) = summary["rows"]
    assert r["solved"] == 3 and r["runs"] == 4 and r["iterations_median"] == 61
    assert r["direct"]["reason"] == fov and not r["direct"]["converged"]
    assert r["direct_paper"]["converged"] and not r["direct_paper"]["verified"]
    assert not passed(summary)  # 75 % < 95 %
    assert passed({"rows": [r | {"success_rate": 1.0}]})
    (a,) = summary["ablation"]
    assert a["no_filter"] == {"runs": 2, "solved": 1, "iterations_median": 1200}
    assert "no_connect" not in a
    md = markdown(TITLE, [], SECTIONS, summary, ReportContext(4, 1.0, "cmd", img="hard/"))
    line = next(x for x in md.splitlines() if x.startswith("| `hard/roll30-one` | field"))
    assert fov in line and "| 3 / 4 | 61 (62) |" in line  # medians over the verified
    assert "| 3 / 4 (61) | 1 / 2 (1200) |" in md
    assert (
        "not converge on 1 of 1 scenarios at lambda = 1 and on 0 of 1 scenarios at lambda = 0.4"
        in md
    )
    assert "converged at t = 9.70 s (closest 87.7, min mu 1.85e+05); fails verify: drift" in md
    assert "(hard/fig_direct_vs_planner_roll30-one.png)" in md


def test_reproduce_hard_one_scenario_end_to_end(tmp_path, capsys):
    """One hard scenario, one seed, no extras: the planner, the direct servo and the paper
    preset run; the report goes between the markers of a hand-written page."""
    out = tmp_path / "hard"
    page = tmp_path / "hard.md"
    page.write_text(f"# Hard goals\n\nHand-written diagnosis.\n\n{BEGIN}\nold\n{END}\n\nMethods.\n")
    rc = main(
        [
            "reproduce",
            "--suite",
            "hard",
            "--seeds",
            "1",
            "--rows",
            "hard/roll15-one:10",
            "--no-extras",
            "--workers",
            "2",
            "--out",
            str(out),
            "--report",
            str(page),
            "--json",
        ]
    )
    agg = json.loads(capsys.readouterr().out)
    assert rc == 0, agg
    (row,) = agg["rows"]
    assert row["scenario"] == "hard/roll15-one" and row["solved"] == row["runs"] == 1
    assert row["direct"]["status"] in ("success", "failure") and row["direct"]["reason"]
    done = read_rows(out / "runs.csv")
    assert sorted(r.experiment for r in done) == ["direct", "paper", "planner"]
    assert (out / "fig_direct_vs_planner_roll15-one.png").stat().st_size > 0
    text = page.read_text()
    assert text.startswith("# Hard goals\n\nHand-written diagnosis.")
    assert text.endswith(f"{END}\n\nMethods.\n") and "old" not in text
    assert "| `hard/roll15-one` |" in text and "--suite hard" in text
    assert "(hard/fig_direct_vs_planner_roll15-one.png)" in text
