"""Tables and figures of ``reactionless reproduce`` (see :mod:`reactionless.reproduce`)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from reactionless.planfile import atomic_write_bytes  # noqa: E402
from reactionless.reproduce import DIRECT_FAILS, PAPER, REMEDY_SUBSTEPS, SINGULAR_SCENARIO  # noqa: E402

__all__ = ["write_outputs", "markdown"]

DPI = 80


def _e(x: float) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return f"{x:.2e}" if (x != 0 and (abs(x) < 1e-2 or abs(x) >= 1e4)) else f"{x:.3g}"


def _pair(v) -> str:
    return f"{_e(v[0])}, {_e(v[1])}"


def _range(r) -> str:
    return f"[{_e(r[0])}, {_e(r[1])}]"


def markdown(agg: dict[str, Any], seeds: int, wall_s: float, command: str, img: str = "") -> str:
    """The tables of a reproduction, as Markdown (figures linked under ``img``)."""
    L = [
        "# Results: Table II over seeds, ablations, baseline, executed motion",
        "",
        f"Regenerate with `{command}` ({seeds} seeds per row; this run took {wall_s:.0f} s of "
        "wall time on the machine it ran on). Every run is re-checked by the `verify` logic; a "
        "run that fails verification counts as a failure. Medians over successful runs, "
        "[min, max] in brackets. Final errors per camera in scaled pixels; joint velocities per arm.",
        "",
        "## Table II: the paper beside ours",
        "",
        "| nature | feat. | success | nodes: paper / ours median [range] | total base reaction [rad]: paper / ours max | "
        "executed attitude drift [rad] max | final joint velocity [rad/s]: paper / ours median | "
        "final error [px]: paper / ours median | iterations | wall time [s] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in agg["rows"]:
        p = PAPER[(r["nature"], r["features"])]
        L.append(
            f"| {r['nature']} | {r['features']} | {r['success_rate'] * 100:.0f} % | "
            f"{p[0]} / {r['nodes_median']:.0f} {_range(r['nodes_range'])} | "
            f"{_e(p[1])} / {_e(r['total_base_reaction_max_rad'])} | "
            f"{_e(r['executed_attitude_drift_max_rad'])} | "
            f"{_pair(p[2])} / {_pair(r['final_joint_velocity_norm_median'])} | "
            f"{_pair(p[3])} / {_pair(r['final_error_px_median'])} | "
            f"{r['iterations_median']:.0f} | {r['wall_time_s_median']:.2f} |"
        )
    L += [
        "",
        "The paper's base reaction is evaluated at the nodes, where the law makes it zero by "
        "construction; so is ours. The *executed* drift is what the robot does when it holds "
        "each sample's joint rates over the interval while the base follows momentum "
        "conservation continuously (fourth-order Magnus re-simulation, `reactionless.execute`).",
        "",
        "## Direction criterion (Section V-B3, Fig. 5)",
        "",
        "Smoothness of the planned part of the path (before settling): RMS of the "
        "finite-difference joint acceleration [rad/s^2] and of the camera-1 feature acceleration "
        "[px/s^2], and the number of velocity sign reversals per joint / per feature (velocities "
        "below 1e-4 ignored). Medians over seeds, with / without the criterion.",
        "",
        "| nature | feat. | success with / without | nodes with / without | joint RMS accel. | "
        "joint reversals | feature RMS accel. | feature reversals |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for e in agg["ablations"].get("direction_criterion", []):
        w, o = e["with"], e["without"]
        L.append(
            f"| {e['nature']} | {e['features']} | {w['success_rate'] * 100:.0f} / "
            f"{o['success_rate'] * 100:.0f} % | {w['nodes_median']:.0f} / {o['nodes_median']:.0f} | "
            f"{_e(w['joint_rms_acceleration_median'])} / {_e(o['joint_rms_acceleration_median'])} | "
            f"{_e(w['joint_reversals_median'])} / {_e(o['joint_reversals_median'])} | "
            f"{_e(w['feature_rms_acceleration_median'])} / {_e(o['feature_rms_acceleration_median'])} | "
            f"{_e(w['feature_reversals_median'])} / {_e(o['feature_reversals_median'])} |"
        )
    if agg["ablations"].get("direction_criterion"):
        L += ["", f"![Fig. 5]({img}fig5_direction_ablation.png)", ""]
    s = agg["ablations"].get("singularity")
    if s:
        w, o = s["with_bound"], s["without_bound"]
        L += [
            "## Singularity bound (Section V-B2, Fig. 7)",
            "",
            f"Scenario `{s['scenario']}` ({s['features']} features; docs/scenarios.md), "
            "mu_min = 1e5 versus no bound.",
            "",
            "| | success | nodes median | min mu on the path: median [min] | peak joint velocity norm [rad/s]: median [max] |",
            "|---|---|---|---|---|",
            f"| with bound | {w['success_rate'] * 100:.0f} % | {w['nodes_median']:.0f} | "
            f"{_e(w['min_mu_median'])} [{_e(w['min_mu_min'])}] | "
            f"{_e(w['peak_joint_velocity_norm_median'])} [{_e(w['peak_joint_velocity_norm_max'])}] |",
            f"| without | {o['success_rate'] * 100:.0f} % | {o['nodes_median']:.0f} | "
            f"{_e(o['min_mu_median'])} [{_e(o['min_mu_min'])}] | "
            f"{_e(o['peak_joint_velocity_norm_median'])} [{_e(o['peak_joint_velocity_norm_max'])}] |",
            "",
            *(
                [
                    f"Without the bound {o['reached_goal_rate'] * 100:.0f} % of the plans reach the goal radius, "
                    f"but {(1 - o['success_rate']) * 100:.0f} % fail verification ({', '.join(o['failed_checks'])}): near the "
                    f"singularity the joint rates reach {_e(o['peak_joint_velocity_norm_max'])} rad/s and the executed "
                    f"attitude drift is {_range(o['executed_attitude_drift_range_rad'])} rad. "
                    "Medians in this table are over all runs when none verified."
                ]
                if o["success_rate"] < 1
                else []
            ),
            "",
            f"![Fig. 7]({img}fig7_singularity.png)",
            "",
        ]
    L += [
        "## Baseline: direct reactionless visual servoing, no planning (ref. [9])",
        "",
        "Closed loop `s_dot = -lambda (s - s_d)` through the same law, same dt, until "
        "convergence, a constraint violation or 60 s.",
        "",
        "| scenario | feat. | bound | reached the goal | outcome | min mu | peak joint velocity [rad/s] |",
        "|---|---|---|---|---|---|---|",
    ]
    for b in agg["baseline"]:
        bound = "none" if b["experiment"] == "direct_unbounded" else "mu >= 1e5"
        L.append(
            f"| {b['scenario']} | {b['features']} | {bound} | {'yes' if b['reached_goal'] else 'no'} | "
            f"{b['reason']} | {_e(b['min_mu'])} | {_e(b['peak_joint_velocity_norm'])} |"
        )
    for p in agg.get("planner_where_direct_fails", []):
        st = p["planner"]
        L.append("")
        L.append(
            f"Planner on `{p['scenario']}` ({p['features']} features): success "
            f"{st['success_rate'] * 100:.0f} % of {st['runs']} seeds, median {st['nodes_median']:.0f} nodes, "
            f"min mu {_e(st['min_mu_min'])}."
        )
    for name, _nf in DIRECT_FAILS if agg.get("planner_where_direct_fails") else ():
        L += ["", f"![direct vs planner, {name}]({img}fig_direct_vs_planner_{name}.png)"]
    L += [
        "",
        "## Feature update: measured (ours) versus integrated (the paper's `s_p + s_dot dt`)",
        "",
        "| nature | feat. | success measured / integrated | nodes | max drift integrated vs measured along the tree [px], median | final error integrated, measured at the end [px] |",
        "|---|---|---|---|---|---|",
    ]
    for e in agg["feature_update"]:
        m, i = e["measured"], e["integrated"]
        L.append(
            f"| {e['nature']} | {e['features']} | {m['success_rate'] * 100:.0f} / "
            f"{i['success_rate'] * 100:.0f} % | {m['nodes_median']:.0f} / {i['nodes_median']:.0f} | "
            f"{_e(i['max_feature_drift_median'])} | {_pair(i['final_error_px_median'])} |"
        )
    L += [
        "",
        f"## Executed base reaction, and the remedy (`substeps = {REMEDY_SUBSTEPS}`)",
        "",
        "| nature | feat. | executed attitude drift [rad]: default median (max) | remedy median (max) | "
        "executed final error [px]: default | remedy | nodes default / remedy |",
        "|---|---|---|---|---|---|---|",
    ]
    for e in agg["executed"]:
        d, r = e["default"], e["remedy"]
        L.append(
            f"| {e['nature']} | {e['features']} | {_e(d['executed_attitude_drift_median_rad'])} "
            f"({_e(d['executed_attitude_drift_max_rad'])}) | {_e(r['executed_attitude_drift_median_rad'])} "
            f"({_e(r['executed_attitude_drift_max_rad'])}) | {_pair(d['executed_final_error_px_median'])} | "
            f"{_pair(r['executed_final_error_px_median'])} | {d['nodes_median']:.0f} / {r['nodes_median']:.0f} |"
        )
    L.append("")
    return "\n".join(L)


def _save(fig, path: Path) -> None:
    atomic_write_bytes(path, lambda f: fig.savefig(f, dpi=DPI, format="png"))
    plt.close(fig)


def _profile(rows, exp, scenario=None, seed=0):
    for r in rows:
        if (
            r["experiment"] == exp
            and "_profiles" in r
            and (scenario is None or r["scenario"] == scenario)
            and r["seed"] == seed
        ):
            return r["_profiles"]
    return None


def figures(rows: list[dict[str, Any]], out: Path) -> list[Path]:
    written = []
    first = next(
        (r["scenario"] for r in rows if r["experiment"] == "table" and "_profiles" in r), None
    )
    w, o = _profile(rows, "table", first), _profile(rows, "no_direction", first)
    if w and o:
        fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), sharex="col")
        for col, (p, label) in enumerate(((w, "with D.C."), (o, "without D.C."))):
            t = np.array(p["time"])
            jv = np.array(p["joint_velocities"])[:, :7]
            fv = np.array(p["feature_velocities"])[:, :3]
            axes[0, col].plot(t, jv)
            axes[0, col].set_title(f"({'ab'[col]}) joint velocities, arm 1, {label}")
            axes[0, col].set_ylabel("rad/s")
            axes[1, col].plot(t, fv)
            axes[1, col].set_title(f"({'cd'[col]}) feature velocities, camera 1, {label}")
            axes[1, col].set_ylabel("px/s (area scaled)")
            axes[1, col].set_xlabel("time [s]")
        fig.suptitle(f"Effect of the direction criterion (Fig. 5), {first}, seed 0")
        fig.tight_layout()
        _save(fig, out / "fig5_direction_ablation.png")
        written.append(out / "fig5_direction_ablation.png")
    on, off = _profile(rows, "singularity_on"), _profile(rows, "singularity_off")
    if on and off:
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
        for p, label, c in ((off, "without bound", "tab:red"), (on, "with mu >= 1e5", "tab:blue")):
            t = np.array(p["time"])
            axes[0].plot(
                t, np.linalg.norm(np.array(p["joint_velocities"]), axis=1), color=c, label=label
            )
            axes[1].plot(t, p["mu"], color=c, label=label)
        axes[1].axhline(1e5, ls="--", color="k", lw=0.8)
        axes[0].set_title("(a) norm of joint velocity")
        axes[0].set_ylabel("|theta_dot| [rad/s]")
        axes[1].set_title("(b) singularity index mu")
        axes[1].set_ylabel("mu [(kg m^2)^3]")
        axes[1].set_yscale("log")
        for ax in axes:
            ax.set_xlabel("time [s]")
            ax.legend(fontsize=8)
        fig.suptitle(f"Singularity avoidance (Fig. 7), {SINGULAR_SCENARIO[0]}, seed 0")
        fig.tight_layout()
        _save(fig, out / "fig7_singularity.png")
        written.append(out / "fig7_singularity.png")
    for name, _nf in DIRECT_FAILS:
        d = _profile(rows, "direct", name)
        pl = _profile(rows, "planner_vs_direct", name) or _profile(rows, "singularity_on", name)
        if not (d and pl):
            continue
        fig, axes = plt.subplots(2, 2, figsize=(10, 7.5))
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
                ax.set_title(f"{label}, camera {cam + 1}\n{p.get('outcome', '')[:60]}", fontsize=9)
                ax.set_xlabel("u [px]")
                ax.set_ylabel("v [px]")
        fig.suptitle(
            f"{name}: direct servoing (top) versus the planner (bottom); blue start, "
            "green last, red x desired centroid"
        )
        fig.tight_layout()
        _save(fig, out / f"fig_direct_vs_planner_{name}.png")
        written.append(out / f"fig_direct_vs_planner_{name}.png")
    return written


def write_outputs(
    rows,
    agg,
    out_dir,
    seeds: int,
    wall_s: float,
    command: str,
    report: str | None = None,
    draw: bool = True,
) -> list[Path]:
    """Write runs.csv, results.json, table.md, results.md and the figures into ``out_dir``;
    also the Markdown to ``report`` (figure links relative to it) when given."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    cols = [k for k in rows[0] if not k.startswith("_")] if rows else []

    def write_csv(f):
        import io

        s = io.StringIO()
        w = csv.DictWriter(s, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(r)
        f.write(s.getvalue().encode())

    atomic_write_bytes(out / "runs.csv", write_csv)
    atomic_write_bytes(out / "results.json", lambda f: f.write(json.dumps(agg, indent=1).encode()))
    md = markdown(agg, seeds, wall_s, command)
    atomic_write_bytes(out / "table.md", lambda f: f.write(md.encode()))
    atomic_write_bytes(out / "results.md", lambda f: f.write(md.encode()))
    written += [out / "runs.csv", out / "results.json", out / "table.md", out / "results.md"]
    if draw:
        written += figures(rows, out)
    if report:
        rp = Path(report)
        import os

        rel = os.path.relpath(out, rp.parent)
        md2 = markdown(agg, seeds, wall_s, command, img=f"{rel}/")
        atomic_write_bytes(rp, lambda f: f.write(md2.encode()))
        written.append(rp)
    return written
