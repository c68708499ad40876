"""``reactionless reproduce``: Table II over many seeds, the ablations and the baseline."""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

from reactionless.cli.common import (
    EXIT_FAILURE,
    EXIT_INTERRUPTED,
    EXIT_OK,
    Stop,
    check_folder,
    progress_bar,
    show_progress,
)
from reactionless.errors import OptionsError

#: More seeds per row than anyone runs (20 give docs/results.md): a typo such as ``1e20`` would
#: otherwise build the job list until memory runs out.
MAX_SEEDS = 100_000


def register(sub) -> None:
    rp = sub.add_parser(
        "reproduce",
        help="Table II over many seeds, the ablations and the baseline (docs/results.md)",
        description="Run the five Table II rows over N seeds, the direction-criterion and "
        "singularity ablations, the direct-servo baseline, the feature-update comparison and the "
        "executed-drift remedy, verifying every run; write runs.csv, table.md, results.md, "
        "results.json and figures. Exit 0 when every Table II row succeeds in >= 95 % of seeds.",
    )
    rp.add_argument("--seeds", type=int, default=20, help="seeds per row (default 20)")
    rp.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    rp.add_argument("--out", default="results", help="output folder (default results/)")
    rp.add_argument(
        "--report", metavar="MD", help="also write the report there (e.g. docs/results.md)"
    )
    rp.add_argument(
        "--rows", help="only these Table II rows, e.g. symmetric:6,extremely-unsymmetric:6"
    )
    rp.add_argument(
        "--no-extras",
        action="store_true",
        help="skip the singularity ablation and the scenarios where direct servoing fails",
    )
    rp.add_argument("--json", action="store_true", help="print one JSON object")
    rp.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    rp.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from reactionless.reproduce import ROWS, aggregate, make_jobs, run_all
    from reactionless.reproduce_report import write_outputs

    out = Path(args.out)
    check_folder(args.out, "--out")
    if args.seeds < 1 or (args.workers is not None and args.workers < 1):
        raise OptionsError("--seeds and --workers must be >= 1")
    if args.seeds > MAX_SEEDS:
        raise OptionsError(f"--seeds: expected at most {MAX_SEEDS} seeds per row, got {args.seeds}")
    workers = args.workers or os.cpu_count() or 1
    rows_sel: list[tuple[str, int]] = list(ROWS)
    if args.rows is not None:
        rows_sel = [_table_row(item, ROWS) for item in args.rows.split(",")]
    jobs = make_jobs(args.seeds, tuple(rows_sel), extras=not args.no_extras)
    bar = progress_bar(show_progress(args), len(jobs), unit="run")

    def progress(done: int, total: int) -> None:
        if bar is not None:
            bar.n = done
            bar.refresh()

    t0 = time.perf_counter()
    with Stop() as stop:
        try:
            rows = run_all(jobs, workers, progress, should_stop=stop)
        finally:
            if bar is not None:
                bar.close()
        interrupted = stop.requested
    wall = time.perf_counter() - t0
    agg = aggregate(rows)
    agg["seeds"] = args.seeds
    agg["runs"] = len(rows)
    agg["wall_time_s"] = wall
    agg["interrupted"] = interrupted
    command = f"reactionless reproduce --seeds {args.seeds} --out {args.out}"
    if args.rows:
        command += f" --rows {args.rows}"
    if args.no_extras:
        command += " --no-extras"
    if args.report:
        command += f" --report {args.report}"
    if rows:
        # interrupted: the tables now, no figures (exit within a second)
        write_outputs(rows, agg, out, args.seeds, wall, command, args.report, draw=not interrupted)
    if args.json:
        print(json.dumps(agg))
    elif not args.quiet:
        print((out / "table.md").read_text() if rows else "no run finished")
        print(
            f"\nwrote {out}/runs.csv, table.md, results.md, results.json and figures "
            f"({len(rows)} runs, {wall:.0f} s)"
        )
    if interrupted:
        return EXIT_INTERRUPTED
    table_rows = agg["rows"]
    ok = bool(table_rows) and all(r["success_rate"] >= 0.95 for r in table_rows)
    return EXIT_OK if ok else EXIT_FAILURE


def _table_row(item: str, rows) -> tuple[str, int]:
    """``NAME[:FEATURES]`` of ``--rows`` as a Table II row (features default to 6)."""
    name, _, nf = item.strip().partition(":")
    row = (name, int(nf)) if nf.strip().isdigit() else (name, 6) if not nf else None
    if row is None or row not in rows:
        raise OptionsError(
            f"--rows {item!r}: not a Table II row; choose from "
            + ", ".join(f"{n}:{f}" for n, f in rows)
        )
    return row
