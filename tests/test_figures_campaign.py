"""Figs. 5b, 5d, 7a and 7b from campaign rows: the ablation pairs are found by their options
(same kind, scenario, features and seed; the profiles stored), drawn by one implementation that
``figures --campaign`` and the reproduce report share."""

from __future__ import annotations

import numpy as np
import pytest

import reactionless.figures_campaign as fc
from reactionless.campaign import ResultsFile, RunRow, columns
from reactionless.cli import main
from reactionless.reproduce_report import Rows
from reactionless.reproduce_table2_figures import fig5, fig7

N = 12


def profile(scale: float, mu_floor: float) -> dict:
    """A stored profile (the keys the worker writes), joint rates scaled by ``scale``."""
    t = np.linspace(0.0, 1.1, N)
    rng = np.random.default_rng(int(scale * 10))
    return {
        "time": t.tolist(),
        "joint_velocities": (scale * rng.normal(size=(N, 14))).tolist(),
        "feature_velocities": rng.normal(size=(N, 8)).tolist(),
        "mu": (mu_floor + 1e5 * (1 + np.cos(3 * t))).tolist(),
        "cameras": ["cam1", "cam2"],
        "camera_slices": [[0, 4], [4, 8]],
        "arm_joints": [list(range(7)), list(range(7, 14))],
        "outcome": "success: goal reached",
    }


def row(key, experiment, seed=0, kind="rrt", dc=True, mu_min=1e5, status="success", **opts):
    options = {"direction_criterion": dc, "mu_min": mu_min, "alpha_deg": 30.0, **opts}
    return RunRow(
        run_key=key,
        experiment=experiment,
        kind=kind,
        scenario="symmetric",
        features=6,
        seed=seed,
        status=status,
        reason="",
        solved=status == "success",
        options=tuple(options.items()),
    )


def rows_of(*rows: RunRow, profiles: dict[str, dict] | None = None) -> Rows:
    store = profiles if profiles is not None else {r.run_key: profile(1.0, 0.0) for r in rows}
    return Rows(rows, store.get)


def test_direction_pair_is_the_same_run_with_and_without_the_criterion():
    rs = rows_of(
        row("off1", "no_dc", seed=1, dc=False),
        row("on0", "base", seed=0),
        row("on1_other", "alpha", seed=1, alpha_deg=60.0),
        row("on1", "base", seed=1),
    )
    (w, _), (o, _) = fc.direction_pair(rs)
    assert (o.run_key, w.run_key) == ("off1", "on1")  # same seed; other options equal preferred


def test_a_pair_needs_both_profiles_stored():
    rs = rows_of(row("off", "no_dc", dc=False), row("on", "base"), profiles={"off": profile(1, 0)})
    assert fc.direction_pair(rs) is None
    assert fc.singularity_pair(rs) is None  # no run with mu_min = 0


def test_singularity_pair_prefers_planner_runs():
    rs = rows_of(
        row("d_off", "direct_unbounded", kind="direct", mu_min=0.0),
        row("d_on", "direct", kind="direct"),
        row("off", "singularity_off", mu_min=0.0),
        row("on", "singularity_on"),
    )
    (w, _), (o, _) = fc.singularity_pair(rs)
    assert (w.run_key, o.run_key) == ("on", "off")


def test_fig7_panels_draw_both_runs_the_bound_and_the_minima():
    import matplotlib.pyplot as plt

    on, off = profile(1.0, 2e5), profile(5.0, 1e3)
    ab = ((row("on", "a"), on), (row("off", "b", mu_min=0.0, status="failure"), off))
    fig, (a, b) = plt.subplots(1, 2)
    fc.joint_rate_norm_panel(a, ab)
    fc.mu_panel(b, ab)
    lines = {ln.get_label(): ln for ln in b.get_lines()}
    assert np.allclose(lines["bound mu_min = 1e+05"].get_ydata(), 1e5)
    minima = sorted(ln.get_ydata()[0] for k, ln in lines.items() if k.startswith("min "))
    assert np.allclose(minima, [min(off["mu"]), min(on["mu"])])
    assert "without bound [FAILURE: partial path]" in lines
    norms = {ln.get_label(): ln.get_ydata() for ln in a.get_lines()}
    expect = np.linalg.norm(np.array(off["joint_velocities"]), axis=1)
    assert np.allclose(norms["without bound [FAILURE: partial path]"], expect)
    plt.close(fig)


@pytest.fixture
def results(tmp_path):
    """A results file (runs.csv + runs.profiles/) of a direction and a bound ablation."""
    path = tmp_path / "runs.csv"
    store = ResultsFile(path, columns(options={"direction_criterion": 1, "mu_min": 1}))
    for r, p in (
        (row("on", "base"), profile(1.0, 2e5)),
        (row("off_dc", "no_dc", dc=False), profile(3.0, 2e5)),
        (row("off_mu", "no_bound", mu_min=0.0), profile(5.0, 1e3)),
    ):
        store.write(RunRow(**{**r.__dict__, "profile": p}))
    store.close()
    return path


def test_figures_campaign_writes_and_names_every_file(results, tmp_path, capsys):
    assert main(["figures", "--campaign", str(results), "--out", str(tmp_path / "f")]) == 0
    names = [
        "fig5b_joint_velocities_no_dc.png",
        "fig5d_feature_velocities_no_dc.png",
        "fig7a_joint_rate_norm.png",
        "fig7b_mu_bound.png",
    ]
    assert capsys.readouterr().out.splitlines() == [f"wrote {tmp_path / 'f' / n}" for n in names]
    for n in names:
        assert (tmp_path / "f" / n).stat().st_size > 5000


def test_reproduce_composites_use_the_same_pairs(results, tmp_path, monkeypatch):
    drawn = []
    monkeypatch.setattr(fc, "joint_velocity_panel", lambda ax, side, what: drawn.append(side[0]))
    import reactionless.reproduce_table2_figures as rf

    monkeypatch.setattr(rf, "joint_velocity_panel", fc.joint_velocity_panel)
    rs = fc.campaign_rows(results)
    assert [p.name for p in fig5(rs, tmp_path)] == ["fig5_direction_ablation.png"]
    assert [r.run_key for r in drawn] == ["on", "off_dc"]
    assert [p.name for p in fig7(rs, tmp_path)] == ["fig7_singularity.png"]


def test_campaign_names_the_results_and_profiles_it_wrote(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text(
        'name = "s"\nseeds = [0]\nscenarios = [{ name = "symmetric", features = 6 }]\n'
        "options = { max_iterations = 5 }\nprofiles = true\n"
    )
    out = tmp_path / "runs.csv"
    assert main(["campaign", str(spec), "--out", str(out), "--workers", "1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert f"wrote {out}" in lines and f"wrote {tmp_path / 'runs.profiles'}" in lines
    profile = fc.read_profile(out, fc.read_rows(out)[0].run_key)
    assert profile["feature_names"][:3] == ["cam1.xg", "cam1.yg", "cam1.a"]
