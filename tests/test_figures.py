"""The figures say what they show: failed plans are marked, legends stay off the data, Fig. 6 is
a deviation with its limits in the caption, Fig. 3 tells start from end, Fig. 4c's lines differ."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from matplotlib.collections import LineCollection

import reactionless.figures as figures
from reactionless.planfile import read_plan, write_plan
from reactionless.planner import ImageSpaceRRT
from reactionless.scenario import load_scenario


def _plan(tmp_path_factory, name: str, max_iterations: int | None = None):
    sc = load_scenario("symmetric")
    opts = sc.options
    if max_iterations:
        opts = dataclasses.replace(opts, max_iterations=max_iterations)
    res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
    path = tmp_path_factory.mktemp(name) / "plan.npz"
    write_plan(path, res, sc.robot, sc.mounts, opts, sc.data)
    return read_plan(path)


@pytest.fixture(scope="module")
def success_plan(tmp_path_factory):
    return _plan(tmp_path_factory, "ok")


@pytest.fixture(scope="module")
def failed_plan(tmp_path_factory):
    plan = _plan(tmp_path_factory, "failed", max_iterations=30)
    assert plan.meta["outcome"]["status"] == "failure"
    return plan


def drawn(plan, out) -> dict[str, object]:
    """Draw every figure of ``plan``, keeping each matplotlib figure (drawn) by file name."""
    kept: dict[str, object] = {}
    real = figures.save

    def keep(fig, path):
        fig.canvas.draw()
        fig.test_renderer = fig.canvas.get_renderer()
        kept[path.name] = fig
        return real(fig, path)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(figures, "save", keep)
        paths = figures.draw_figures(plan, out)
    assert [p.name for p in paths] == list(kept) and all(p.exists() for p in paths)
    return kept


@pytest.fixture(scope="module")
def success_figs(success_plan, tmp_path_factory):
    return drawn(success_plan, tmp_path_factory.mktemp("figs"))


def titles(fig) -> list[str]:
    out = [fig._suptitle.get_text()] if fig._suptitle else []
    return out + [ax.get_title() for ax in fig.axes]


def test_every_title_marks_a_failed_plan(failed_plan, success_figs, tmp_path):
    for name, fig in drawn(failed_plan, tmp_path).items():
        assert any("FAILED plan, partial path" in t for t in titles(fig)), name
    for name, fig in success_figs.items():
        assert not any("FAILED" in t for t in titles(fig)), name


def test_no_legend_over_data(success_figs):
    for name, fig in success_figs.items():
        renderer = fig.test_renderer
        legends = [ax.get_legend() for ax in fig.axes if ax.get_legend()] + list(fig.legends)
        assert legends, name
        for leg in legends:
            b = leg.get_window_extent(renderer)
            for ax in fig.axes:
                a = ax.get_window_extent(renderer)
                overlap = min(a.x1, b.x1) > max(a.x0, b.x0) and min(a.y1, b.y1) > max(a.y0, b.y0)
                assert not overlap, f"{name}: legend over the axes {ax.get_title()!r}"


def test_fig6_is_the_deviation_from_the_start_with_limits_in_the_caption(
    success_plan, success_figs
):
    fig = success_figs["fig6_joint_angles.png"]
    th = success_plan["joint_positions"]
    for ax in fig.axes:
        curves = [ln for ln in ax.get_lines() if len(ln.get_ydata()) == len(th)]
        assert len(curves) == 7
        for ln in curves:
            y = np.asarray(ln.get_ydata())
            assert y[0] == 0.0
            j = success_plan.meta["joint_names"].index(ln.get_label())
            assert np.allclose(y, th[:, j] - th[0, j])
    caption = fig._supxlabel.get_text()
    assert "Joint limits [-3.142, 3.142] rad" in caption and "closest approach" in caption


def test_fig3_tells_start_from_end_and_draws_paths_and_frusta(success_plan, success_figs):
    fig = success_figs["fig3_robot.png"]
    ax = fig.axes[0]
    by_label = {ln.get_label(): ln for ln in ax.get_lines()}
    start, end = by_label["start"], by_label["end"]
    assert (start.get_linestyle(), start.get_color()) != (end.get_linestyle(), end.get_color())
    assert "camera frusta" in by_label
    paths = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == success_plan.n_samples]
    assert len(paths) == 2  # one line per end effector, through every sample
    assert len(fig.axes) == 3  # the scene and one zoom per arm


def test_feature_lines_of_a_panel_differ_in_style(success_plan, success_figs):
    fig = success_figs["fig4c_feature_error.png"]
    for ax in fig.axes:
        lines = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == success_plan.n_samples]
        styles = {(ln.get_linestyle(), ln.get_linewidth()) for ln in lines}
        assert len(lines) == 3 and len(styles) == len(lines)


def test_figures_style_five_features_apart():
    # 10 features: five per camera, each with its own (style, width) so none hides another
    assert len({(str(s), w) for s, w in zip(figures.STYLES, figures.WIDTHS, strict=True)}) == 5


def test_tree_figure_draws_every_edge(success_plan, success_figs):
    kept = success_figs
    parent = success_plan["tree_parent"]
    for k in (1, 2):
        ax = kept[f"tree_camera{k}.png"].axes[0]
        (lc,) = [c for c in ax.collections if isinstance(c, LineCollection)]
        assert len(lc.get_segments()) == int((parent >= 0).sum())


def test_fig7b_draws_the_bound_and_marks_the_minimum(success_plan, success_figs):
    ax = success_figs["fig7b_mu.png"].axes[0]
    mu = success_plan.arrays["mu"]
    mu_min = success_plan.meta["planner"]["mu_min"]
    assert mu_min > 0
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    bound = lines[f"bound mu_min = {mu_min:.3g}"]
    assert np.allclose(bound.get_ydata(), mu_min)
    (marker,) = [ln for k, ln in lines.items() if k.startswith("minimum")]
    assert marker.get_ydata()[0] == mu.min()
    assert f"({mu.min() / mu_min:.2f} x mu_min)" in marker.get_label()
    assert ax.get_yscale() == "log"
