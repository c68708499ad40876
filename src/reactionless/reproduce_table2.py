"""The report sections of the ``table2`` suite (``src/reactionless/campaigns/table2.toml``):
Table II beside the paper, the ablations, the baseline, the feature update, executed motion."""

from __future__ import annotations

from typing import Any

from reactionless.reproduce import PAPER
from reactionless.reproduce_report import (
    ReportContext,
    Rows,
    Section,
    fmt,
    fmt_cams,
    fmt_count,
    fmt_count_range,
    fmt_range,
    pct,
    stats,
)
from reactionless.reproduce_table2_figures import fig5, fig7, fig_direct_vs_planner

__all__ = ["PAPER", "SECTIONS", "TITLE", "intro", "passed"]

TITLE = "Results: Table II over seeds, ablations, baseline, executed motion"


def intro(ctx: ReportContext) -> list[str]:
    return [
        f"Regenerate with `{ctx.command}` (up to {ctx.seeds} seeds per row: the tables say "
        "how many runs each figure is over; the runs took "
        f"{ctx.worker_s / 60:.0f} min of worker time in all, on the machine they ran on, which "
        "may have been shared and loaded: times are not benchmarks, see docs/performance.md). "
        "The runs are the campaign `src/reactionless/campaigns/table2.toml` "
        "(docs/campaigns.md), one row each in `runs.csv`; every run is re-checked by the "
        "`verify` logic and a run that fails verification counts as a failure. Medians over "
        "successful runs, [min, max] in brackets. Feature errors per camera in scaled pixels; "
        "joint velocities per arm (the arm carrying that camera). The ablations and extras "
        "(direction criterion, feature update, Euler step, singularity bound, planner versus "
        "direct) run on at most the first 5 seeds (`max_seeds` in the spec) and are compared "
        "with the Table II runs of the same seeds.",
    ]


def passed(summary: dict[str, Any]) -> bool:
    """The suite's verdict (exit 0): every Table II row solved in >= 95 % of its seeds."""
    rows = summary.get("rows", [])
    return bool(rows) and all(r["success_rate"] >= 0.95 for r in rows)


# -- Table II -------------------------------------------------------------------------------------
def _table(rows: Rows) -> list[dict[str, Any]]:
    out = []
    for name, nf in rows.pairs("table"):
        st = stats(rows.of("table", name, nf))
        out.append({"nature": name, "features": nf, **st})
    return out


def _table_md(rows: list[dict[str, Any]], ctx: ReportContext) -> list[str]:
    L = [
        "## Table II: the paper beside ours, at the goal radius",
        "",
        "The paper stops planning when the goal radius is reached; we then add settling nodes "
        "(the same law, from the last node, until the joint rates and the feature error are "
        "small; docs/planner.md). The paper's columns are therefore compared with ours **at the "
        "moment the radius is reached** (the last sample before settling, `settle_from - 1`) and "
        "node counts **without** the settling nodes; the next table gives the same after "
        "settling. The gain lambda = 0.4 of the scenarios was **chosen to match the paper's node "
        "counts** (docs/planner.md: over 5 seeds of the symmetric 6-feature case, lambda = 1 "
        "gave a median of 635 nodes, 0.5 gave 1,243, 0.4 gave 1,675; the paper: 1,515), so node "
        "counts agreeing with the paper's are by construction, not a finding.",
        "",
        "| nature | feat. | solved / runs | nodes without settling: paper / ours median [range] | "
        "total base reaction [rad]: paper / ours max | joint velocity at the radius [rad/s]: "
        "paper / ours median | feature error at the radius [px]: paper / ours median | "
        "iterations | wall time [s] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        p = PAPER.get((r["nature"], r["features"]), (None, None, (None,), (None,)))
        L.append(
            f"| {r['nature']} | {r['features']} | {r['solved']}/{r['runs']} | "
            f"{p[0] if p[0] is not None else '-'} / {fmt_count(r['nodes_before_settling_median'])} "
            f"{fmt_count_range(r['nodes_before_settling_range'])} | "
            f"{fmt(p[1])} / {fmt(r['total_base_reaction_rad_max'])} | "
            f"{fmt_cams(p[2])} / {fmt_cams(r['joint_velocity_norm_at_radius_median'])} | "
            f"{fmt_cams(p[3])} / {fmt_cams(r['feature_error_px_at_radius_median'])} | "
            f"{fmt_count(r['iterations_median'])} | {r['wall_time_s_median']:.2f} |"
        )
    L += [
        "",
        "The paper's base reaction is evaluated at the nodes, where the law makes it zero by "
        "construction; so is ours.",
        "",
        "### After settling",
        "",
        "| nature | feat. | nodes with settling: median [range] | settling nodes median | "
        "final joint velocity [rad/s]: paper / ours median | final feature error [px]: paper / "
        "ours median | executed attitude drift [rad] max | executed final feature error [px] "
        "median |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        p = PAPER.get((r["nature"], r["features"]), (None, None, (None,), (None,)))
        L.append(
            f"| {r['nature']} | {r['features']} | {fmt_count(r['nodes_median'])} "
            f"{fmt_count_range(r['nodes_range'])} | {fmt_count(r['settle_steps_median'])} | "
            f"{fmt_cams(p[2])} / {fmt_cams(r['final_joint_velocity_norm_median'])} | "
            f"{fmt_cams(p[3])} / {fmt_cams(r['final_feature_error_px_median'])} | "
            f"{fmt(r['executed_attitude_drift_rad_max'])} | "
            f"{fmt_cams(r['executed_final_feature_error_px_median'])} |"
        )
    L += [
        "",
        "The *executed* drift is what the robot does between the samples while the base follows "
        "momentum conservation continuously (fourth-order Magnus re-simulation, "
        "`reactionless.execute`): for version-2 (RK4) plans the joints follow the plan file's "
        "cubic Hermite through the samples and their rates at both ends of each interval; for "
        "Euler plans each sample's joint rates are held over its interval (docs/plan-file.md).",
        "",
    ]
    return L


# -- direction criterion --------------------------------------------------------------------------
def _direction(rows: Rows) -> list[dict[str, Any]]:
    out = []
    for name, nf in rows.pairs("table"):
        o = rows.of("no_direction", name, nf)
        if o:
            w = stats(rows.same_seeds("table", o))
            out.append({"nature": name, "features": nf, "with": w, "without": stats(o)})
    return out


def _direction_md(entries: list[dict[str, Any]], ctx: ReportContext) -> list[str]:
    L = [
        "## Direction criterion (Section V-B3, Fig. 5)",
        "",
        "Smoothness of the planned part of the path (before settling): RMS of the "
        "finite-difference joint acceleration [rad/s^2] and of the first camera's feature "
        "acceleration [px/s^2], and the number of velocity sign reversals per joint / per feature "
        "(velocities below 1e-4 ignored). Medians over seeds, with / without the criterion; "
        "nodes without settling.",
        "",
        "| nature | feat. | success with / without | nodes with / without | joint RMS accel. | "
        "joint reversals | feature RMS accel. | feature reversals |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for e in entries:
        w, o = e["with"], e["without"]

        def pair(k: str, w=w, o=o) -> str:
            f = fmt_count if k.startswith("nodes") else fmt
            return f"{f(w[k])} / {f(o[k])}"

        L.append(
            f"| {e['nature']} | {e['features']} | {w['success_rate'] * 100:.0f} / "
            f"{o['success_rate'] * 100:.0f} % | {pair('nodes_before_settling_median')} | "
            f"{pair('joint_rms_acceleration_median')} | {pair('joint_reversals_median')} | "
            f"{pair('feature_rms_acceleration_median')} | {pair('feature_reversals_median')} |"
        )
    return [*L, "", f"![Fig. 5]({ctx.img}fig5_direction_ablation.png)", ""]


# -- singularity bound ----------------------------------------------------------------------------
def _singularity(rows: Rows) -> dict[str, Any] | None:
    pairs = rows.pairs("singularity_on")
    if not pairs or not rows.of("singularity_off"):
        return None
    name, nf = pairs[0]
    return {
        "scenario": name,
        "features": nf,
        "with_bound": stats(rows.of("singularity_on", name, nf)),
        "without_bound": stats(rows.of("singularity_off", name, nf)),
    }


def _singularity_md(s: dict[str, Any], ctx: ReportContext) -> list[str]:
    w, o = s["with_bound"], s["without_bound"]

    def line(label: str, x: dict[str, Any]) -> str:
        return (
            f"| {label} | {pct(x['success_rate'])} | "
            f"{fmt_count(x['nodes_before_settling_median'])} | "
            f"{fmt(x['min_mu_median'])} [{fmt(x['min_mu_min'])}] | "
            f"{fmt(x['peak_joint_velocity_norm_median'])} "
            f"[{fmt(x['peak_joint_velocity_norm_max'])}] |"
        )

    L = [
        "## Singularity bound (Section V-B2, Fig. 7)",
        "",
        f"Scenario `{s['scenario']}` ({s['features']} features; docs/scenarios.md), "
        "mu_min = 1e5 versus no bound.",
        "",
        "| | success | nodes without settling, median | min mu on the path: median [min] | "
        "peak joint velocity norm [rad/s]: median [max] |",
        "|---|---|---|---|---|",
        line("with bound", w),
        line("without", o),
        "",
    ]
    if o["success_rate"] < 1:
        L += [
            f"Without the bound {pct(o['reached_goal_rate'])} of the plans reach the goal radius, "
            f"but {pct(1 - o['success_rate'])} fail verification "
            f"({', '.join(o['failed_checks'])}): near the singularity the joint rates reach "
            f"{fmt(o['peak_joint_velocity_norm_max'])} rad/s and the executed attitude drift is "
            f"{fmt_range(o['executed_attitude_drift_rad_range_all'])} rad. Medians in this table "
            "are over all runs when none verified.",
            "",
        ]
    return [*L, f"![Fig. 7]({ctx.img}fig7_singularity.png)", ""]


# -- baseline -------------------------------------------------------------------------------------
def _baseline(rows: Rows) -> dict[str, Any]:
    runs = []
    for exp in ("direct", "direct_fails", "direct_unbounded"):
        for r in rows.of(exp):
            runs.append(
                {
                    "experiment": exp,
                    "scenario": r.scenario,
                    "features": r.features,
                    "bound": r.option_dict.get("mu_min", 0.0) > 0,
                    "reached_goal": r.solved,
                    "status": r.status,
                    "reason": r.reason,
                    "min_mu": r.min_mu,
                    "peak_joint_velocity_norm": r.peak_joint_velocity_norm,
                }
            )
    planner = []
    for exp, name, nf in (
        *(("planner_vs_direct", n, f) for n, f in rows.pairs("planner_vs_direct")),
        *(("singularity_on", n, f) for n, f in rows.pairs("singularity_on")),
    ):
        planner.append({"scenario": name, "features": nf, "planner": stats(rows.of(exp, name, nf))})
    return {"direct": runs, "planner_where_direct_fails": planner} if runs else {}


def _baseline_md(b: dict[str, Any], ctx: ReportContext) -> list[str]:
    L = [
        "## Baseline: direct reactionless visual servoing, no planning (ref. [9])",
        "",
        "Closed loop `s_dot = -lambda (s - s_d)` through the same law, same dt, until "
        "convergence, a constraint violation or 60 s.",
        "",
        "| scenario | feat. | bound | reached the goal | outcome | min mu | "
        "peak joint velocity [rad/s] |",
        "|---|---|---|---|---|---|---|",
    ]
    for d in b["direct"]:
        L.append(
            f"| {d['scenario']} | {d['features']} | {'mu >= 1e5' if d['bound'] else 'none'} | "
            f"{'yes' if d['reached_goal'] else 'no'} | {d['reason']} | {fmt(d['min_mu'])} | "
            f"{fmt(d['peak_joint_velocity_norm'])} |"
        )
    for p in b["planner_where_direct_fails"]:
        st = p["planner"]
        L += [
            "",
            f"Planner on `{p['scenario']}` ({p['features']} features): success "
            f"{pct(st['success_rate'])} of {st['runs']} seeds, median "
            f"{fmt_count(st['nodes_before_settling_median'])} nodes without settling "
            f"({fmt_count(st['nodes_median'])} with), min mu {fmt(st['min_mu_min'])}.",
        ]
    for p in b["planner_where_direct_fails"]:
        L += [
            "",
            f"![direct vs planner, {p['scenario']}]"
            f"({ctx.img}fig_direct_vs_planner_{p['scenario']}.png)",
        ]
    return [*L, ""]


# -- feature update, executed motion --------------------------------------------------------------
def _versus(rows: Rows, exp: str, a: str, b: str) -> list[dict[str, Any]]:
    out = []
    for name, nf in rows.pairs("table"):
        other = rows.of(exp, name, nf)
        if other:
            out.append(
                {
                    "nature": name,
                    "features": nf,
                    a: stats(rows.same_seeds("table", other)),
                    b: stats(other),
                }
            )
    return out


def _feature_update_md(entries: list[dict[str, Any]], ctx: ReportContext) -> list[str]:
    L = [
        "## Feature update: measured (ours) versus integrated (the paper's `s_p + s_dot dt`)",
        "",
        "| nature | feat. | success measured / integrated | nodes without settling | max drift "
        "integrated vs measured along the tree [px], median | final feature error integrated, "
        "measured at the end [px] |",
        "|---|---|---|---|---|---|",
    ]
    for e in entries:
        m, i = e["measured"], e["integrated"]
        L.append(
            f"| {e['nature']} | {e['features']} | {m['success_rate'] * 100:.0f} / "
            f"{i['success_rate'] * 100:.0f} % | {fmt_count(m['nodes_before_settling_median'])} / "
            f"{fmt_count(i['nodes_before_settling_median'])} | "
            f"{fmt(i['max_feature_drift_px_median'])} | "
            f"{fmt_cams(i['final_feature_error_px_median'])} |"
        )
    return [*L, ""]


def _executed_md(entries: list[dict[str, Any]], ctx: ReportContext) -> list[str]:
    L = [
        "## Executed base reaction: the fourth-order step (ours) versus the paper's Euler step",
        "",
        'The scenarios\' planner (`integrator = "rk4"`, the default of every preset) against '
        "the same planner with `integrator = \"euler\"` (the paper's step: each node's joint "
        "rates held over the step). The executed drift is the base attitude change of the "
        "re-simulated motion between the samples (`reactionless.execute`); `verify` bounds it "
        "by 1e-9 rad for fourth-order (version-2) plans and by 1e-4 rad for Euler plans.",
        "",
        "| nature | feat. | executed attitude drift [rad]: rk4 median (max) | euler median "
        "(max) | executed final feature error [px]: rk4 | euler | nodes without settling "
        "rk4 / euler |",
        "|---|---|---|---|---|---|---|",
    ]
    for e in entries:
        d, r = e["rk4"], e["euler"]
        L.append(
            f"| {e['nature']} | {e['features']} | {fmt(d['executed_attitude_drift_rad_median'])} "
            f"({fmt(d['executed_attitude_drift_rad_max'])}) | "
            f"{fmt(r['executed_attitude_drift_rad_median'])} "
            f"({fmt(r['executed_attitude_drift_rad_max'])}) | "
            f"{fmt_cams(d['executed_final_feature_error_px_median'])} | "
            f"{fmt_cams(r['executed_final_feature_error_px_median'])} | "
            f"{fmt_count(d['nodes_before_settling_median'])} / "
            f"{fmt_count(r['nodes_before_settling_median'])} |"
        )
    return [*L, ""]


SECTIONS = (
    Section("rows", _table, _table_md),
    Section("direction_criterion", _direction, _direction_md, fig5),
    Section("singularity", _singularity, _singularity_md, fig7),
    Section("baseline", _baseline, _baseline_md, fig_direct_vs_planner),
    Section(
        "feature_update",
        lambda rows: _versus(rows, "integrated", "measured", "integrated"),
        _feature_update_md,
    ),
    Section("executed", lambda rows: _versus(rows, "euler", "rk4", "euler"), _executed_md),
)
