"""``reactionless reproduce``: a shipped campaign suite (default ``table2``: Table II over many
seeds, the ablations, the baseline) and its report (docs/results.md, docs/campaigns.md)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from reactionless.cli.common import (
    EXIT_FAILURE,
    EXIT_INTERRUPTED,
    EXIT_OK,
    Stop,
    check_folder,
    jsonable,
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
        description="Run a shipped campaign suite and write its report. The default suite, "
        "table2, runs the five Table II rows over N seeds, the direction-criterion and "
        "singularity ablations, the direct-servo baseline, the feature-update comparison and the "
        "fourth-order versus Euler executed drift, verifying every run; it writes runs.csv, "
        "table.md, results.md, results.json and figures. Exit 0 when every Table II row "
        "succeeds in >= 95 % of seeds. "
        "The hard suite runs the 15 hard goals (docs/hard.md): direct servo, planner, paper "
        "preset and ablations; exit 0 when the planner is verified on >= 95 % of every "
        "scenario's seeds.",
    )
    rp.add_argument(
        "--suite",
        default="table2",
        metavar="NAME",
        help="the shipped suite to run: table2 (default: Table II, ablations, baseline) or hard "
        "(the hard goals, docs/hard.md); docs/campaigns.md",
    )
    rp.add_argument("--seeds", type=int, default=20, help="seeds per row (default 20)")
    rp.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    rp.add_argument("--out", default="results", help="output folder (default results/)")
    rp.add_argument(
        "--report", metavar="MD", help="also write the report there (e.g. docs/results.md)"
    )
    rp.add_argument(
        "--rows",
        help="only these scenario rows of the suite, e.g. symmetric:6,extremely-unsymmetric:6 "
        "or hard/roll30-one:10",
    )
    rp.add_argument(
        "--no-extras",
        action="store_true",
        help="skip the experiments tagged extra (table2: the singularity ablation and the "
        "scenarios where direct servoing fails; hard: the ablations)",
    )
    rp.add_argument(
        "--resume",
        action="store_true",
        help="keep the runs already in OUT/runs.csv and do only the others (default: afresh)",
    )
    rp.add_argument(
        "--report-only",
        action="store_true",
        help="run nothing: rebuild the report from the suite's runs already in OUT/runs.csv",
    )
    rp.add_argument("--json", action="store_true", help="print one JSON object")
    rp.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    rp.set_defaults(func=run)


def _parse_rows(text: str | None) -> list[tuple[str, int]] | None:
    """``--rows NAME[:FEATURES],...`` (features default to 6); ``None`` keeps every row. An
    empty or malformed item is an error, never a silent "all rows"."""
    if text is None:
        return None
    out = []
    for item in text.split(","):
        name, _, nf = item.strip().partition(":")
        try:
            if not name:
                raise ValueError
            out.append((name, int(nf or 6)))
        except ValueError:
            raise OptionsError(f"--rows {item!r}: expected SCENARIO[:FEATURES]") from None
    return out


def run_bar(enabled: bool, total: int):
    """A progress bar of runs on stderr (None when disabled) and its ``progress`` callback."""
    if not enabled:
        return None, None
    from tqdm import tqdm

    bar = tqdm(total=total, unit="run", file=sys.stderr, dynamic_ncols=True, leave=False)

    def progress(done: int, total: int, solved: int, lost: int) -> None:
        bar.n = done
        bar.set_postfix_str(f"solved={solved} lost={lost}", refresh=False)
        bar.refresh()

    return bar, progress


def run(args: argparse.Namespace) -> int:
    from reactionless.reproduce import DEFAULT_SUITE, load_suite, reproduce, select

    out = Path(args.out)
    check_folder(args.out, "--out")
    if args.seeds < 1 or (args.workers is not None and args.workers < 1):
        raise OptionsError("--seeds and --workers must be >= 1")
    if args.seeds > MAX_SEEDS:
        raise OptionsError(f"--seeds: expected at most {MAX_SEEDS} seeds per row, got {args.seeds}")
    rows = _parse_rows(args.rows)
    spec = select(load_suite(args.suite, args.seeds), rows, extras=not args.no_extras)
    command = f"reactionless reproduce --seeds {args.seeds} --out {args.out}"
    if args.suite != DEFAULT_SUITE:
        command += f" --suite {args.suite}"
    if args.rows:
        command += f" --rows {args.rows}"
    if args.no_extras:
        command += " --no-extras"
    if args.report:
        command += f" --report {args.report}"
    bar, progress = run_bar(show_progress(args), len(spec.runs))
    with Stop() as stop:
        try:
            rep = reproduce(
                out,
                suite_name=args.suite,
                seeds=args.seeds,
                rows=rows,
                extras=not args.no_extras,
                workers=args.workers,
                should_stop=stop,
                progress=progress,
                resume=args.resume,
                command=command,
                report=args.report,
                run=not args.report_only,
            )
        finally:
            if bar is not None:
                bar.close()
    summary = dict(rep.summary)
    summary.update(
        suite=args.suite,
        seeds=args.seeds,
        runs=len(rep.rows),
        wall_time_s=rep.wall_s,
        interrupted=rep.interrupted,
    )
    if args.json:
        print(json.dumps(jsonable(summary), default=str))
    elif not args.quiet:
        print((out / "table.md").read_text() if rep.rows else "no run finished")
        for p in rep.written:
            print(f"wrote {p}")
        print(f"{len(rep.rows)} runs, {rep.wall_s:.0f} s")
    if rep.interrupted:
        print(
            f"reactionless: interrupted; finished runs are in {out / 'runs.csv'} "
            "(--resume continues)",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    if rep.campaign.lost:
        return EXIT_FAILURE
    return EXIT_OK if rep.passed else EXIT_FAILURE
