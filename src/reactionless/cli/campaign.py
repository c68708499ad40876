"""``reactionless campaign SPEC``: scenarios x seeds x an option grid, one CSV row per run."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from reactionless.cli.common import Stop, show_progress
from reactionless.cli.reproduce import run_bar


def register(sub) -> None:
    cp = sub.add_parser(
        "campaign",
        help="run scenarios x seeds x a grid of planner options, one CSV row per run",
        description="Run a campaign spec (docs/campaigns.md) on local processes or a Dask "
        "cluster; rows are appended as runs finish and runs already in --out are skipped "
        "(resumable). Exit 0 when every run has a row, 1 when some were lost.",
    )
    cp.add_argument("spec", help="campaign spec (.toml)")
    cp.add_argument(
        "--workers", type=int, help="local worker processes (default: the usable cores)"
    )
    cp.add_argument(
        "--scheduler", metavar="ADDRESS", help="existing Dask scheduler, e.g. tcp://head:8786"
    )
    cp.add_argument(
        "--backend",
        choices=["processes", "dask"],
        default="processes",
        help="without --scheduler: local processes (default) or a Dask LocalCluster on 127.0.0.1",
    )
    cp.add_argument("--out", help="results CSV (default: SPEC's name with .csv, here)")
    cp.add_argument("--max-runs", type=int, help="stop after this many new runs")
    cp.add_argument(
        "--parquet",
        metavar="PATH",
        help="also write this spec's rows as Parquet (needs the [parquet] extra: pyarrow)",
    )
    cp.add_argument("--json", action="store_true", help="print one JSON summary object")
    cp.add_argument("--quiet", action="store_true", help="print nothing but errors")
    cp.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from reactionless.campaign import load_spec, run_campaign, summary_table
    from reactionless.errors import CampaignError

    if args.scheduler and args.workers is not None:
        raise CampaignError(
            "--workers and --scheduler exclude each other (the cluster has its own)"
        )
    spec = load_spec(args.spec)
    if args.parquet and not Path(args.parquet).resolve().parent.is_dir():
        raise CampaignError(f"--parquet {args.parquet!r}: its folder does not exist")
    out = args.out or f"{Path(args.spec).stem}.csv"
    bar, progress = run_bar(show_progress(args), len(spec.runs))
    with Stop() as stop:
        try:
            report = run_campaign(
                spec,
                out,
                workers=args.workers,
                scheduler=args.scheduler,
                backend=args.backend,
                should_stop=stop,
                max_runs=args.max_runs,
                progress=progress,
            )
        finally:
            if bar is not None:
                bar.close()
    from reactionless.campaign.store import profiles_dir

    written = [Path(out)]
    if any(r.profile for r in spec.runs) and profiles_dir(out).is_dir():
        written.append(profiles_dir(out))  # the stored profiles (figures --campaign)
    if report.keys:  # OMPL's benchmark log, one per problem (Planner Arena)
        from reactionless.campaign.export import run_settings, to_ompl_logs

        written += to_ompl_logs(
            out,
            keys=report.keys,
            name=spec.name,
            grid_keys=spec.grid_keys,
            settings=run_settings(spec),
        )
    if args.parquet:
        from reactionless.campaign import to_parquet

        written.append(to_parquet(out, args.parquet, report.keys))
    if args.json:
        print(json.dumps(report.to_dict(), default=str))
    elif not args.quiet:
        d = report.to_dict()
        print(
            f"campaign {spec.name}: {d['runs_total']} runs on {report.backend}; "
            f"{d['runs_done_before']} already in {out}, {d['runs_completed']} now, "
            f"{d['runs_remaining']} remaining"
            + (f", {d['runs_lost']} lost" if report.lost else "")
            + (" (interrupted)" if report.interrupted else "")
        )
        if report.dropped_partial_row:
            print(f"dropped an incomplete last row of {out} (it is run again)")
        print(summary_table(report))
        for lost in report.lost:
            print(
                f"lost: {lost['scenario']} {lost['features']} features seed {lost['seed']} "
                f"{lost['options']} after {lost['attempts']} attempts: {lost['error']}"
            )
        for p in written:
            print(f"wrote {p}")
    if report.interrupted:
        print(
            "reactionless: interrupted; finished runs are saved, run again to resume",
            file=sys.stderr,
        )
    return report.exit_code
