"""The figures of the ``table2`` suite's report, drawn from stored run profiles: Fig. 5 (the
direction criterion), Fig. 7 (the singularity bound), direct servoing versus the planner."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from reactionless.figures_campaign import (  # noqa: E402
    direction_pair,
    feature_velocity_panel,
    joint_rate_norm_panel,
    joint_velocity_panel,
    mu_panel,
    singularity_pair,
)
from reactionless.planfile import atomic_write_bytes  # noqa: E402
from reactionless.reproduce_report import Rows  # noqa: E402

__all__ = ["direct_vs_planner", "fig5", "fig7", "fig_direct_vs_planner"]

DPI = 80


def _save(fig, path: Path) -> Path:
    atomic_write_bytes(path, lambda f: fig.savefig(f, dpi=DPI, format="png"))
    plt.close(fig)
    return path


def fig5(rows: Rows, out: Path) -> list[Path]:
    """Joint and feature velocities of the first arm and camera, with / without the criterion
    (the panels of :mod:`reactionless.figures_campaign`)."""
    ab = direction_pair(rows)
    if ab is None:
        return []
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), sharex="col")
    for col, (side, label) in enumerate(((ab[0], "with D.C."), (ab[1], "without D.C."))):
        joint_velocity_panel(axes[0, col], side, f"({'ab'[col]}) {label}")
        feature_velocity_panel(axes[1, col], side, f"({'cd'[col]}) {label}")
    r = ab[1][0]
    fig.suptitle(f"Effect of the direction criterion (Fig. 5), {r.scenario}, seed {r.seed}")
    fig.tight_layout()
    return [_save(fig, out / "fig5_direction_ablation.png")]


def fig7(rows: Rows, out: Path) -> list[Path]:
    """Joint-rate norm and singularity index with and without the bound."""
    ab = singularity_pair(rows)
    if ab is None:
        return []
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.4))
    joint_rate_norm_panel(axes[0], ab)
    mu_panel(axes[1], ab)
    for ax in axes:
        ax.legend(fontsize=7)
    r = ab[1][0]
    fig.suptitle(f"Singularity avoidance (Fig. 7), {r.scenario}, seed {r.seed}")
    fig.tight_layout()
    return [_save(fig, out / "fig7_singularity.png")]


def fig_direct_vs_planner(rows: Rows, out: Path) -> list[Path]:
    """The table2 suite's direct-versus-planner figures: where direct servoing fails."""
    return direct_vs_planner(rows, out, "direct_fails", ("planner_vs_direct", "singularity_on"))


def direct_vs_planner(rows: Rows, out: Path, direct: str, planners: tuple[str, ...]) -> list[Path]:
    """Image trajectories of direct servoing (top) and the planner (bottom), per camera, one
    figure per scenario of experiment ``direct`` (``fig_direct_vs_planner_NAME.png``, NAME
    without its suite prefix), the planner's profile from the first of ``planners`` that has
    one for that scenario."""
    written = []
    for name, _nf in rows.pairs(direct):
        d = rows.profile(direct, name)
        pl = next((p for e in planners if (p := rows.profile(e, name))), None)
        if not (d and pl):
            continue
        written.append(_direct_vs_planner(d, pl, name, out))
    return written


def _direct_vs_planner(d: dict, pl: dict, name: str, out: Path) -> Path:
    corners0 = np.array(d["corners_px"])
    n_cam = corners0.shape[1]
    fig, axes = plt.subplots(2, n_cam, figsize=(5 * n_cam, 7.5), squeeze=False)
    for row, (p, label) in enumerate(((d, "direct servo"), (pl, "planner"))):
        corners = np.array(p["corners_px"])
        for cam in range(corners.shape[1]):
            ax = axes[row, cam]
            W, H = p["image"][cam]
            ax.add_patch(plt.Rectangle((-0.5, -0.5), W, H, fill=False, color="k"))
            step = max(1, len(corners) // 20)
            for i in range(0, len(corners), step):
                c = corners[i, cam]
                ax.plot(*np.vstack([c, c[:1]]).T, color="0.7", lw=0.6)
            for last, colour in ((0, "tab:blue"), (-1, "tab:green")):
                c = corners[last, cam]
                ax.plot(*np.vstack([c, c[:1]]).T, color=colour, lw=2)
            k = len(p["desired"]) // corners.shape[1]
            ax.plot(p["desired"][cam * k], p["desired"][cam * k + 1], "rx", ms=9, mew=2)
            ax.set_xlim(-0.1 * W, 1.1 * W)
            ax.set_ylim(1.1 * H, -0.1 * H)
            ax.set_aspect("equal")
            ax.set_title(f"{label}, {p['cameras'][cam]}\n{p.get('outcome', '')[:60]}", fontsize=9)
            ax.set_xlabel("u [px]")
            ax.set_ylabel("v [px]")
    fig.suptitle(
        f"{name}: direct servoing (top) versus the planner (bottom); blue start, "
        "green last, red x desired centroid"
    )
    fig.tight_layout()
    return _save(fig, out / f"fig_direct_vs_planner_{name.rsplit('/', 1)[-1]}.png")
