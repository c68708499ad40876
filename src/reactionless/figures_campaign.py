"""The paper's ablation figures, drawn from campaign rows and the profiles the harness stores
(``profiles = true`` in a spec): Figs. 5b and 5d (without the direction criterion) and Fig. 7
(with / without the singularity bound). ``reactionless figures --campaign RUNS.csv`` and the
``table2`` report of ``reactionless reproduce`` both draw them here.

An ablation is found by its options, not by experiment names: Fig. 5 pairs a run with
``direction_criterion = false`` with a run of the same kind, scenario, feature count and seed
that has the criterion; Fig. 7 pairs a run with ``mu_min = 0`` with one that has a bound
``mu_min > 0``. The first such pair (in row order) with both profiles stored is drawn.

Files: ``fig5b_joint_velocities_no_dc.png``, ``fig5d_feature_velocities_no_dc.png``,
``fig7a_joint_rate_norm.png``, ``fig7b_mu_bound.png``.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from reactionless.campaign import RunRow, read_profile, read_rows  # noqa: E402
from reactionless.figures_3d import save  # noqa: E402
from reactionless.reproduce_report import Rows  # noqa: E402

__all__ = [
    "Ablation",
    "campaign_rows",
    "direction_pair",
    "singularity_pair",
    "joint_velocity_panel",
    "feature_velocity_panel",
    "joint_rate_norm_panel",
    "mu_panel",
    "draw_campaign_figures",
]

#: (row, its profile): one side of an ablation
Side = tuple[RunRow, dict[str, Any]]
#: (with the rule, without the rule)
Ablation = tuple[Side, Side]

WITH, WITHOUT = "tab:blue", "tab:red"
#: the curve without the rule is drawn wide and under: it stays visible where the two agree
STYLE = {WITHOUT: {"lw": 3.5, "alpha": 0.6, "zorder": 2}, WITH: {"lw": 1.5, "zorder": 3}}


def campaign_rows(path: str | Path) -> Rows:
    """The rows of a results file (``runs.csv``) with its stored profiles (``runs.profiles/``)."""
    return Rows(read_rows(path), lambda key: read_profile(path, key))


def _pair(rows: Rows, key: str, off: Callable[[Any], bool], on: Callable[[Any], bool]):
    """The first (with, without) pair of runs of one kind, scenario, feature count and seed
    whose profiles are stored, ``key`` off in one and on in the other; a partner whose other
    options are equal is preferred, planner runs before direct ones. None when there is none."""

    def rest(r: RunRow) -> dict[str, Any]:
        return {k: v for k, v in r.option_dict.items() if k != key}

    candidates = sorted(rows.rows, key=lambda r: r.kind != "rrt")  # stable: row order kept
    for r in candidates:
        if not off(_opt(r, key)) or (p_off := rows.profile_of(r)) is None:
            continue
        ident = (r.kind, r.scenario, r.features, r.seed)
        partners = [
            o
            for o in rows.rows
            if (o.kind, o.scenario, o.features, o.seed) == ident and on(_opt(o, key))
        ]
        partners.sort(key=lambda o: rest(o) != rest(r))
        for o in partners:
            if (p_on := rows.profile_of(o)) is not None:
                return (o, p_on), (r, p_off)
    return None


def _opt(r: RunRow, name: str) -> Any:
    return r.option_dict.get(name)


def direction_pair(rows: Rows) -> Ablation | None:
    """Fig. 5: a run with the direction criterion and the same run without it."""
    return _pair(rows, "direction_criterion", lambda v: v is False, lambda v: v is not False)


def singularity_pair(rows: Rows) -> Ablation | None:
    """Fig. 7: a run with the bound ``mu >= mu_min > 0`` and the same run with ``mu_min = 0``."""
    return _pair(rows, "mu_min", lambda v: v == 0.0, lambda v: (v or 0.0) > 0.0)


def _label(r: RunRow) -> str:
    return f"{r.experiment}, {r.scenario} ({r.features} features), seed {r.seed}"


def _status(r: RunRow) -> str:
    return "" if r.status == "success" else f" [{r.status.upper()}: partial path]"


def joint_velocity_panel(ax, side: Side, what: str) -> None:
    """Joint velocities [rad/s] of the first arm over time [s] (Fig. 5a / 5b)."""
    r, p = side
    t = np.array(p["time"])
    jv = np.array(p["joint_velocities"])
    for n, j in enumerate(p["arm_joints"][0]):
        ax.plot(t, jv[:, j], label=f"joint {n + 1}")
    ax.set_title(f"joint velocities, arm 1, {what}{_status(r)}", fontsize=9)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("joint velocity [rad/s]")


def feature_velocity_panel(ax, side: Side, what: str) -> None:
    """Feature velocities of the first camera over time [s], area scaled (Fig. 5c / 5d)."""
    r, p = side
    t = np.array(p["time"])
    fv = np.array(p["feature_velocities"])
    lo, hi = p["camera_slices"][0]
    names = p.get("feature_names") or [f"feature {n + 1}" for n in range(fv.shape[1])]
    for n in range(lo, hi):
        ax.plot(t, fv[:, n], label=names[n])
    ax.set_title(f"feature velocities, {p['cameras'][0]}, {what}{_status(r)}", fontsize=9)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("feature velocity [px/s] (area scaled)")


def joint_rate_norm_panel(ax, ab: Ablation) -> None:
    """Norm of the joint-velocity vector [rad/s], with (blue) and without (red) the bound
    (Fig. 7a)."""
    (w, pw), (o, po) = ab
    for (r, p), label, c in ((o, po), "without bound", WITHOUT), ((w, pw), "with bound", WITH):
        t = np.array(p["time"])
        norm = np.linalg.norm(np.array(p["joint_velocities"]), axis=1)
        ax.plot(t, norm, color=c, label=f"{label}{_status(r)}", **STYLE[c])
    ax.set_title("(a) norm of the joint velocity vector", fontsize=9)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("|theta_dot| [rad/s]")


def mu_panel(ax, ab: Ablation) -> None:
    """Singularity index mu [(kg m^2)^3] with and without the bound (Fig. 7b): the bound line
    ``mu_min`` labelled, each curve's minimum marked."""
    (w, pw), (o, po) = ab
    mu_min = float(_opt(w, "mu_min"))
    for (r, p), label, c in ((o, po), "without bound", WITHOUT), ((w, pw), "with bound", WITH):
        t, mu = np.array(p["time"]), np.array(p["mu"])
        ax.plot(t, mu, color=c, label=f"{label}{_status(r)}", **STYLE[c])
        k = int(np.argmin(mu))
        ax.plot(
            t[k], mu[k], "v", color=c, ms=8, zorder=4, label=f"min {mu[k]:.3g} at t = {t[k]:.2f} s"
        )
    ax.axhline(mu_min, ls="--", color="k", lw=1, label=f"bound mu_min = {mu_min:.3g}")
    ax.set_yscale("log")
    ax.set_title("(b) singularity index mu", fontsize=9)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("mu [(kg m^2)^3]")


def _legend_below(ax, ncol: int = 2) -> None:
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=ncol, fontsize=7, frameon=False)


def _single(panel, side_or_ab, title: str, path: Path, *args) -> Path:
    fig, ax = plt.subplots(figsize=(6.4, 4.6), layout="constrained")
    panel(ax, side_or_ab, *args)
    _legend_below(ax, ncol=4 if args else 2)
    fig.suptitle(title, fontsize=10)
    return save(fig, path)


def draw_campaign_figures(rows: Rows, out: str | Path) -> list[Path]:
    """Figs. 5b, 5d, 7a and 7b from the rows' ablation pairs (what has no pair is left out)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    dc = direction_pair(rows)
    if dc is not None:
        off = dc[1]
        sub = _label(off[0])
        written.append(
            _single(
                joint_velocity_panel,
                off,
                f"Fig. 5b: without D.C.\n{sub}",
                out / "fig5b_joint_velocities_no_dc.png",
                "without D.C.",
            )
        )
        written.append(
            _single(
                feature_velocity_panel,
                off,
                f"Fig. 5d: without D.C.\n{sub}",
                out / "fig5d_feature_velocities_no_dc.png",
                "without D.C.",
            )
        )
    sg = singularity_pair(rows)
    if sg is not None:
        sub = _label(sg[1][0])
        written.append(
            _single(
                joint_rate_norm_panel,
                sg,
                f"Fig. 7a: singularity bound\n{sub}",
                out / "fig7a_joint_rate_norm.png",
            )
        )
        written.append(
            _single(mu_panel, sg, f"Fig. 7b: singularity bound\n{sub}", out / "fig7b_mu_bound.png")
        )
    return written
