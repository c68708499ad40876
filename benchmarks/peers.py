"""OMPL's control planners beside ours on the same physics: ``python -m benchmarks --peers``.

The runs are the campaign ``benchmarks/peers.toml`` on the one harness (``reactionless
campaign``'s driver, worker, rows and results file; OMPL's planners are its ``kind = "ompl"``,
:mod:`reactionless.campaign.ompl_peer`), one fresh process per run (OMPL's ``RNG.setSeed``
only takes effect before its first random number). The report is the section of
docs/performance.md between :data:`BEGIN` and :data:`END`; the main benchmark run keeps it
(:func:`keep_section`).

    python -m benchmarks --peers            # the full run (525 runs); writes docs/performance.md
    python -m benchmarks --peers --quick    # 1 seed, symmetric-6, ours-default and ompl-RRT
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
import tomllib
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "benchmarks" / "peers.toml"
BEGIN, END = "<!-- peers:begin -->", "<!-- peers:end -->"
#: the quick variant: one seed, one scenario, two planners, a tiny budget [s]
QUICK = {"scenarios": ["symmetric"], "experiments": ("ours-default", "ompl-RRT"), "budget": 1.0}
#: verify checks an OMPL path fails by construction: it ends moving (no settling to rest)
REST_CHECKS = {"outcome", "final_joint_velocity"}
#: a run is over its budget when its time exceeds the budget by more than 10 % (OMPL's solve
#: returns after the propagation in progress: 0.05-0.3 s late)
OVERRUN = 1.1
TABLE2 = ("symmetric", "moderately-unsymmetric", "extremely-unsymmetric")


def load(quick: bool = False, budget: float | None = None):
    """The peers campaign spec (the quick variant with ``quick``; ``budget`` [s] replaces the
    wall-time budget of every run)."""
    from reactionless.campaign import parse_spec

    data = tomllib.loads(SPEC.read_text())
    if quick:
        data["seeds"] = [0]
        data["scenarios"] = [{"name": s, "features": 6} for s in QUICK["scenarios"]]
        data["experiments"] = [e for e in data["experiments"] if e["name"] in QUICK["experiments"]]
        budget = QUICK["budget"] if budget is None else budget
    if budget is not None:
        data["options"] = data.get("options", {}) | {"time_limit": float(budget)}
    return parse_spec(data, str(SPEC), SPEC.parent)


def summarize(rows, budget: float = float("inf")) -> list[dict]:
    """Per planner x scenario row: runs, goal radius reached, verified, median time to the
    first solution, median closest distance, median propagation steps / iterations, and the
    runs that overran the wall-time ``budget`` [s] (ours checks it before every extension)."""
    groups: dict[tuple, list] = {}
    for r in rows:
        groups.setdefault((r.experiment, r.scenario, r.features), []).append(r)
    out = []
    for (exp, scenario, features), rs in groups.items():
        reached = [r for r in rs if r.status in ("success", "unsettled")]
        ompl = rs[0].kind == "ompl"

        def motion_ok(r, ompl: bool = ompl) -> bool:
            if not ompl:
                return bool(r.solved)
            failed = {f for f in (r.verify_failures or "").split(";") if f}
            return r.verified is not None and failed <= REST_CHECKS

        times = [r.time for r in reached if r.time is not None]
        best = [r.best_distance for r in rs if r.best_distance is not None]
        out.append(
            {
                "planner": exp,
                "kind": rs[0].kind,
                "scenario": scenario,
                "features": features,
                "runs": len(rs),
                "reached": len(reached),
                "verified": sum(motion_ok(r) for r in reached),
                "median_time_s": statistics.median(times) if times else None,
                "median_best_distance": statistics.median(best) if best else None,
                "median_steps": statistics.median(r.iterations or 0 for r in rs),
                "over_budget": sum((r.time or 0.0) > OVERRUN * budget for r in rs),
                "reached_in_budget": sum((r.time or 0.0) <= OVERRUN * budget for r in reached),
                "statuses": dict(Counter(r.status for r in rs)),
            }
        )
    return out


def better(summary: list[dict]) -> list[str]:
    """Sentences (computed from the summary): every scenario where an OMPL planner reached the
    goal more often than one of our presets, or came closer to it."""
    by = {(g["planner"], g["scenario"], g["features"]): g for g in summary}
    ours = sorted({g["planner"] for g in summary if g["kind"] != "ompl"})
    out = []
    for g in summary:
        if g["kind"] != "ompl":
            continue
        for o in ours:
            h = by.get((o, g["scenario"], g["features"]))
            if h is None:
                continue
            name = f"{g['scenario']} ({g['features']})"
            if g["reached"] > h["reached"]:
                out.append(
                    f"- {name}: {g['planner']} reached the goal in {g['reached']}/{g['runs']} "
                    f"runs, {o} in {h['reached']}/{h['runs']}."
                )
            elif (
                h["reached"] == 0
                and g["median_best_distance"] is not None
                and h["median_best_distance"] is not None
                and g["median_best_distance"] < h["median_best_distance"]
            ):
                out.append(
                    f"- {name}: neither reached the goal; {g['planner']} came closer "
                    f"({g['median_best_distance']:.2f} px against {h['median_best_distance']:.2f}"
                    f" px for {o})."
                )
    return out or [
        "Nowhere in this run: no OMPL planner reached a goal more often than our "
        "planner, nor came closer to a goal that ours did not reach."
    ]


def _f(v, fmt: str) -> str:
    return "-" if v is None else format(v, fmt)


def section(summary: list[dict], ctx: dict) -> str:
    """The Markdown section (between the markers)."""
    planners = list(dict.fromkeys(g["planner"] for g in summary))
    probs = list(dict.fromkeys((g["scenario"], g["features"]) for g in summary))
    by = {(g["planner"], g["scenario"], g["features"]): g for g in summary}
    L = [
        BEGIN,
        "## Peers: OMPL's control planners on the same physics",
        "",
        f"Generated by `{ctx['command']}` ({ctx['date']}; {ctx['runs']} runs, "
        f"{ctx['wall_s'] / 60:.1f} min wall time on {ctx['workers']}, "
        f"load average {ctx['load']} at the start and {ctx.get('load_end', '-')} at the end: "
        "**timings are loaded**, steps per run are what a loaded core gives). The runs are the "
        'campaign `benchmarks/peers.toml` on the one harness (docs/campaigns.md, "OMPL '
        'peers"), one fresh process per run, results in `' + ctx["results"] + "`.",
        "",
        f"Every run has the same wall-time budget, **{ctx['budget']:g} s**, seeds "
        f"{ctx['seeds']}. OMPL (`ompl` {ctx['ompl_version']} from the package index, its "
        "control planners) gets our problem: the control is a desired scaled feature velocity, "
        "each component bounded, held for 1-10 steps of 0.1 s; one step is our planner's "
        "extension step (the reactionless law, RK4, 2 substeps, every stage checked, joint-rate "
        "limits); our constraints are the validity checker (joint limits, field of view, "
        "`mu >= mu_min`, a regular law); the goal is a scaled feature distance below the "
        "radius (1 px). OMPL's state: the scaled features (its distance) and the configuration "
        "(weight 0, carried by propagation). Settings: "
        + "; ".join(ctx["settings"])
        + ". SST and PDST: ompl 2.0.1's Python bindings define no constructor for them.",
        "",
        "*reached*: runs whose tree reached the goal radius within the budget; *verified*: "
        "ours: `solved` (success and every `verify` check); OMPL: the replayed path passes "
        "every `verify` check but the two an OMPL path fails by construction (it ends moving: "
        "`outcome` unsettled, `final_joint_velocity`). *time*: median time to the first "
        "solution over the reached runs (ours: the plan's wall time, settling included). "
        "*closest*: median over runs of the smallest scaled feature distance to the goal "
        "reached by any state. *steps*: median iterations (ours) or propagation steps (OMPL). "
        "*over budget*: runs whose time exceeded the budget by more than 10 % (OMPL stops on "
        "time; ours checks "
        "the clock before every extension, connect chains and settling included, so it can "
        "overrun by one extension and the building of its result); *reached within budget*: "
        "reached runs whose whole time, settling included, stayed within the budget.",
        "",
        "### Summary",
        "",
        "| planner | suite | reached | reached within budget | verified | median time [s] "
        "| median closest [px] | over budget |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for p in planners:
        for suite, keep in (
            ("Table II", lambda s: s in TABLE2),
            ("hard", lambda s: s.startswith("hard/")),
        ):
            gs = [g for g in summary if g["planner"] == p and keep(g["scenario"])]
            if not gs:
                continue
            n = sum(g["runs"] for g in gs)
            reached = sum(g["reached"] for g in gs)
            ver = sum(g["verified"] for g in gs)
            t = [g["median_time_s"] for g in gs if g["median_time_s"] is not None]
            d = [g["median_best_distance"] for g in gs if g["median_best_distance"] is not None]
            over = sum(g["over_budget"] for g in gs)
            inb = sum(g["reached_in_budget"] for g in gs)
            L.append(
                f"| {p} | {suite} | {reached}/{n} | {inb}/{n} | {ver}/{n} | "
                f"{_f(statistics.median(t) if t else None, '.2f')} | "
                f"{_f(statistics.median(d) if d else None, '.2f')} | {over} |"
            )
    L += ["", "Outcomes (statuses of all runs):", ""]
    for p in planners:
        c: Counter[str] = Counter()
        for g in summary:
            if g["planner"] == p:
                c.update(g["statuses"])
        L.append(f"- {p}: " + ", ".join(f"{k} {v}" for k, v in sorted(c.items())))
    L += [
        "",
        "### Per scenario",
        "",
        "Each cell: reached/runs, verified, median time [s], median closest [px], median steps.",
        "",
        "| scenario | " + " | ".join(planners) + " |",
        "|---|" + "---|" * len(planners),
    ]
    for sc, nf in probs:
        cells = []
        for p in planners:
            g = by.get((p, sc, nf))
            cells.append(
                "-"
                if g is None
                else f"{g['reached']}/{g['runs']}, {g['verified']}, "
                f"{_f(g['median_time_s'], '.2f')} s, {_f(g['median_best_distance'], '.2f')} px, "
                f"{_f(g['median_steps'], '.0f')}"
            )
        L.append(f"| {sc} ({nf}) | " + " | ".join(cells) + " |")
    L += ["", "### Where OMPL does better", "", *better(summary), "", END]
    return "\n".join(L) + "\n"


def splice(path: Path, text: str) -> None:
    """Put ``text`` (with its markers) into ``path``: in place of the marked part, else at
    the end."""
    old = path.read_text() if path.exists() else ""
    if BEGIN in old and END in old:
        head, rest = old.split(BEGIN, 1)
        tail = rest.split(END, 1)[1].lstrip("\n")
        new = head + text + (("\n" + tail) if tail else "")
    else:
        new = old.rstrip("\n") + ("\n\n" if old else "") + text
    path.write_text(new)


def keep_section(md: str, path: str | Path) -> str:
    """``md`` with the peers section of the file at ``path`` (when it has one) appended: the
    main benchmark run rewrites docs/performance.md without erasing this section."""
    p = Path(path)
    old = p.read_text() if p.exists() else ""
    if BEGIN not in old or END not in old or BEGIN in md:
        return md
    block = BEGIN + old.split(BEGIN, 1)[1].split(END, 1)[0] + END + "\n"
    return md.rstrip("\n") + "\n\n" + block


def _settings(spec) -> list[str]:
    seen: dict[str, str] = {}
    for r in spec.runs:
        if r.kind == "ompl" and r.experiment not in seen:
            o = dict(r.ompl)
            gb = f"goal bias {o['goal_bias']:g}, " if o["planner"] == "RRT" else ""
            seen[r.experiment] = (
                f"{o['planner']}: {gb}control bound ±{o['control_bound']:g} scaled px/s, "
                f"{o['min_steps']}-{o['max_steps']} steps per control"
            )
    return list(seen.values()) + [
        "KPIECE1 and EST keep OMPL's goal bias (0.05): the bindings expose no setter"
    ]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m benchmarks --peers",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--quick", action="store_true", help="1 seed, 1 scenario, 2 planners, 1 s")
    ap.add_argument("--budget", type=float, default=None, help="wall-time budget per run [s]")
    ap.add_argument("--workers", type=int, default=None, help="local worker processes")
    ap.add_argument(
        "--report-only",
        action="store_true",
        help="no runs: the section again from the stored results (and their .json)",
    )
    ap.add_argument("--results", default=None, help="results CSV (default benchmarks/peers.csv)")
    ap.add_argument(
        "--out", default=None, help="Markdown (default docs/performance.md; quick: none)"
    )
    args = ap.parse_args(argv)
    from reactionless.campaign import read_rows, run_campaign
    from reactionless.campaign.export import run_settings, to_ompl_logs
    from reactionless.campaign.ompl_peer import need_ompl
    from reactionless.errors import ReactionlessError

    try:
        need_ompl()
        spec = load(args.quick, args.budget)
    except ReactionlessError as exc:
        print(f"python -m benchmarks --peers: {exc}", file=sys.stderr)
        return 2
    from importlib.metadata import version

    q = args.quick
    results = Path(args.results or ROOT / "benchmarks" / ("peers-quick.csv" if q else "peers.csv"))
    load0 = " / ".join(f"{x:.1f}" for x in os.getloadavg())
    t0 = time.perf_counter()
    done = [0]

    def progress(n, total, solved, lost):
        done[0] = n
        print(f"\rpeers: {n}/{total} runs", end="", file=sys.stderr, flush=True)

    meta = results.with_suffix(".json")
    if args.report_only:  # the section again from the stored rows (no run)
        try:
            ctx = json.loads(meta.read_text())
        except (OSError, ValueError) as exc:
            print(f"python -m benchmarks --peers: {meta}: no stored run ({exc})", file=sys.stderr)
            return 2
        keys = [r.key for r in spec.runs]
        lost = []
    else:
        report = run_campaign(spec, results, workers=args.workers, progress=progress, fresh=True)
        print(file=sys.stderr)
        keys, lost = list(report.keys), report.lost
        seeds = sorted({r.seed for r in spec.runs})
        ctx = {
            "command": "python -m benchmarks --peers" + (" --quick" if q else ""),
            "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
            "wall_s": time.perf_counter() - t0,
            "workers": report.backend,
            "load": load0,
            "load_end": " / ".join(f"{x:.1f}" for x in os.getloadavg()),
            "results": str(results.relative_to(ROOT) if results.is_relative_to(ROOT) else results),
            "budget": float(dict(spec.runs[0].options)["time_limit"]),
            "seeds": f"{seeds[0]}-{seeds[-1]}" if len(seeds) > 1 else str(seeds[0]),
            "ompl_version": version("ompl"),
        }
        meta.write_text(json.dumps(ctx, indent=1))
    rows = read_rows(results, keys)
    logs = to_ompl_logs(results, keys=keys, name=spec.name, settings=run_settings(spec))
    summary = summarize(rows, ctx["budget"])
    ctx = ctx | {"runs": len(rows), "settings": _settings(spec)}
    text = section(summary, ctx)
    out = args.out or (None if q else str(ROOT / "docs" / "performance.md"))
    if out:
        splice(Path(out), text)
    print(text)
    for p in [results, meta, *logs, *([Path(out)] if out else [])]:
        print(f"wrote {p}")
    return 0 if not lost else 1
