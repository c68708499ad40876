"""``reactionless campaign SPEC``: scenarios x seeds x an option grid, one CSV row per run."""

from __future__ import annotations

import argparse

from reactionless.cli.common import Stop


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
    cp.add_argument("--json", action="store_true", help="print one JSON summary object")
    cp.add_argument("--quiet", action="store_true", help="print nothing but errors")
    cp.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from reactionless.campaign import cli_main

    with Stop() as stop:
        return cli_main(args, should_stop=stop)
