"""OMPL's control planners on our problem (``kind = "ompl"``, ``python -m benchmarks --peers``):
the propagator is our extension step, the validity checker is our constraints, the quick peers
run writes a row per planner, and a missing ``ompl`` is a one-line error naming the extra."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from reactionless.campaign import parse_spec, read_rows
from reactionless.campaign.ompl_peer import OmplProblem, OmplSettings
from reactionless.errors import CampaignError
from reactionless.planner import ImageSpaceRRT, PlannerOptions
from reactionless.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
#: makes ``import ompl`` fail in a subprocess (as without the [peers] extra)
NO_OMPL = (
    "import sys; [sys.modules.__setitem__(m, None) for m in "
    "('ompl', 'ompl.base', 'ompl.control', 'ompl.util')]; "
)


@pytest.fixture(scope="module")
def problem():
    sc = load_scenario("symmetric", features=6)
    opts = PlannerOptions.from_dict(sc.options.to_dict() | {"substeps": 2})
    return sc, OmplProblem(sc.system(), opts, sc.q_init, sc.desired_features)


def state(problem: OmplProblem, q: np.ndarray) -> list[list[float]]:
    """A compound state as plain lists (``state[0]`` features, ``state[1]`` configuration)."""
    st = problem.system.evaluate(q)
    return [list(problem.S * st.features), list(q)]


def test_one_propagation_is_the_planners_extension_step(problem):
    sc, p = problem
    rng = np.random.default_rng(3)
    for _ in range(3):
        zdot = rng.uniform(-8.0, 8.0, p.m)  # scaled px/s
        start = state(p, sc.q_init)
        result = [[0.0] * p.m, [0.0] * p.nq]
        p.propagate(start, list(zdot), p.options.dt, result)
        # the planner's own step from the same node with the same feature rate
        rrt = ImageSpaceRRT(p.system, p.options)
        st0 = p.system.evaluate(sc.q_init)
        step = rrt._step(sc.q_init, st0.law.J_r, st0.B_r, zdot / p.S, st0.features)
        assert step.ok
        np.testing.assert_allclose(result[1], step.end.q, rtol=0, atol=1e-12)
        np.testing.assert_allclose(result[0], p.S * step.end.state.features, rtol=0, atol=1e-12)
        assert np.linalg.norm(np.array(result[1]) - sc.q_init) > 1e-4  # it moved


def test_a_failed_step_leaves_a_state_the_checker_rejects(problem):
    sc, p = problem
    zdot = np.full(p.m, 1e4)  # far beyond the joint-rate limits
    result = [[0.0] * p.m, [0.0] * p.nq]
    p.propagate(state(p, sc.q_init), list(zdot), p.options.dt, result)
    assert not np.isfinite(result[1]).any()
    assert p.is_valid(result) is False
    assert p.rejections.get("joint_rate", 0) >= 1


@pytest.mark.parametrize("case", ["joint_limit", "singularity", "field_of_view"])
def test_the_validity_checker_is_our_constraints(problem, case):
    sc, p = problem
    q = sc.q_init.copy()
    opts = p.options
    if case == "joint_limit":
        q[7] = p.system.robot.upper[0] + 0.05
    elif case == "singularity":
        opts = PlannerOptions.from_dict(opts.to_dict() | {"mu_min": 1e30})
    else:  # turn the base until the targets leave the images
        c, s = np.cos(0.35), np.sin(0.35)
        q[3:7] = [0.0, 0.0, s, c]
    checker = OmplProblem(p.system, opts, sc.q_init, sc.desired_features)
    cause = checker.constraints.check(p.system.evaluate(q))
    assert cause == case  # our constraints reject it ...
    assert checker.is_valid(state(checker, q)) is False  # ... and so does OMPL's checker
    assert checker.rejections[case] == 1
    ok = OmplProblem(p.system, p.options, sc.q_init, sc.desired_features)
    assert ok.constraints.check(p.system.evaluate(sc.q_init)) is None
    assert ok.is_valid(state(ok, sc.q_init)) is True  # the start they accept, it accepts


def test_settings_are_validated_in_one_line():
    assert OmplSettings.from_dict({"planner": "KPIECE1"}).planner == "KPIECE1"
    for bad, words in (
        ({"planner": "SST"}, "no constructor"),
        ({"planner": "PRM"}, "expected one of RRT, KPIECE1, EST"),
        ({"control_bound": 0}, "expected > 0"),
        ({"min_steps": 5, "max_steps": 2}, ">= min_steps"),
        ({"goal_bias": 2.0}, "0 <= goal_bias <= 1"),
        ({"step": 1}, "unknown key"),
    ):
        with pytest.raises(CampaignError, match=words) as err:
            OmplSettings.from_dict(bad)
        assert "\n" not in str(err.value)
    base = {"scenarios": ["symmetric"], "features": 6, "seeds": [0]}
    with pytest.raises(CampaignError, match=r"experiments\[0\]\.ompl\.planner"):
        parse_spec(base | {"experiments": [{"name": "x", "kind": "ompl", "ompl": {"planner": 1}}]})
    with pytest.raises(CampaignError, match='ompl: only for kind = "ompl"'):
        parse_spec(base | {"ompl": {"planner": "RRT"}})
    spec = parse_spec(
        base
        | {
            "experiments": [
                {"name": "a", "kind": "ompl", "ompl": {"planner": "RRT"}},
                {"name": "b", "kind": "ompl", "ompl": {"planner": "RRT", "control_bound": 5}},
            ]
        }
    )
    a, b = spec.runs
    assert a.key != b.key  # the settings are part of the run key
    assert a.worker_kwargs(True)["ompl"]["planner"] == "RRT"


def _run(args: list[str], prelude: str = "", timeout: float = 900) -> subprocess.CompletedProcess:
    code = prelude + "from benchmarks.__main__ import main; sys.exit(main(sys.argv[1:]))"
    if "import sys" not in prelude:
        code = "import sys; " + code
    return subprocess.run(
        [sys.executable, "-c", code, *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=os.environ | {"PYTHONWARNINGS": "ignore"},
    )


def test_without_ompl_peers_is_one_line_naming_the_extra(tmp_path):
    res = _run(["--peers", "--quick", "--results", str(tmp_path / "r.csv")], NO_OMPL, 300)
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "reactionless[peers]" in lines[0], res.stderr
    assert not (tmp_path / "r.csv").exists()


def test_quick_peers_run_writes_rows_for_each_planner(tmp_path):
    pytest.importorskip("ompl")
    csv, md = tmp_path / "peers.csv", tmp_path / "perf.md"
    md.write_text("# Performance\n\nkept text\n")
    res = _run(["--peers", "--quick", "--results", str(csv), "--out", str(md)])
    assert res.returncode == 0, res.stderr[-3000:]
    rows = read_rows(csv)
    assert sorted(r.experiment for r in rows) == ["ompl-RRT", "ours-default"]
    assert {r.kind for r in rows} == {"ompl", "rrt"}
    assert all(r.status != "error" for r in rows), [r.reason for r in rows]
    ompl = next(r for r in rows if r.kind == "ompl")
    assert ompl.iterations > 0 and ompl.best_distance < 200  # it propagated and measured
    assert ompl.verified is not None  # its path was replayed and verified ...
    assert "does not replay" not in ompl.reason  # ... to OMPL's own last state, bit for bit
    assert len({r.worker for r in rows}) == 2  # one process per run
    text = md.read_text()
    assert text.startswith("# Performance\n\nkept text\n")
    assert "<!-- peers:begin -->" in text and "<!-- peers:end -->" in text
    assert "| ompl-RRT | Table II |" in text and "| ours-default | Table II |" in text
    assert (tmp_path / "peers.ompl" / "symmetric-6.log").is_file()


def test_the_main_benchmark_report_keeps_the_peers_section(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT))
    from benchmarks.peers import BEGIN, END, keep_section, splice

    md = tmp_path / "performance.md"
    md.write_text("# old main report\n")
    splice(md, f"{BEGIN}\npeers table\n{END}\n")
    assert md.read_text() == f"# old main report\n\n{BEGIN}\npeers table\n{END}\n"
    new = keep_section("# new main report\n", md)
    assert new == f"# new main report\n\n{BEGIN}\npeers table\n{END}\n"
    md.write_text(new)
    splice(md, f"{BEGIN}\nnew table\n{END}\n")
    assert md.read_text() == f"# new main report\n\n{BEGIN}\nnew table\n{END}\n"


def test_one_run_per_process_gives_every_run_a_fresh_process(tmp_path):
    """OMPL's ``RNG.setSeed`` only takes effect before its first random number: campaigns with
    OMPL runs give every run a new process (forked from a preloaded server)."""
    from reactionless.campaign.backends import LocalProcesses, single_thread_env

    for fresh, distinct in ((True, 3), (False, 1)):
        be = LocalProcesses(1, one_run_per_process=fresh)
        with single_thread_env():
            be.start()
            try:
                pids = {be.submit(os.getpid, {}, "k", 0).result(timeout=300) for _ in range(3)}
            finally:
                be.close(kill=False)
        assert len(pids) == distinct
    from reactionless.campaign import run_campaign

    spec = parse_spec(
        {
            "scenarios": ["symmetric"],
            "features": 6,
            "seeds": [0],
            "experiments": [{"name": "o", "kind": "ompl"}, {"name": "ours"}],
        }
    )
    if importlib.util.find_spec("ompl") is not None:
        report = run_campaign(spec, tmp_path / "r.csv", workers=1, max_runs=0)
        assert report.backend.endswith("(one run per process)")
