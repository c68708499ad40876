"""``reactionless figures PLAN`` / ``reactionless figures --campaign RUNS.csv``: draw the
paper's figures from a plan file, or its ablation figures from a campaign's rows."""

from __future__ import annotations

import argparse

from reactionless.cli.common import EXIT_OK, check_folder


def register(sub) -> None:
    f = sub.add_parser(
        "figures",
        help="draw the paper's figures from a plan file or a campaign's rows",
        description="Draw Figs. 3, 4a-d, 5a, 5c, 6 and 7b of the paper as PNGs from a plan "
        "file, or with --campaign RUNS.csv the ablation figures 5b, 5d (without the direction "
        "criterion), 7a and 7b (with / without the singularity bound) from a campaign's rows "
        "and the profiles it stored (experiments with profiles = true).",
    )
    f.add_argument("plan", nargs="?", help="plan file (.npz)")
    f.add_argument("--campaign", metavar="RUNS.csv", help="results file of `reactionless campaign`")
    f.add_argument("--out", default="figures", help="output folder (default figures/)")
    f.add_argument("--quiet", action="store_true", help="do not list the files written")
    f.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from reactionless.errors import ReactionlessError

    if (args.plan is None) == (args.campaign is None):
        raise ReactionlessError("figures: give a plan file or --campaign RUNS.csv (one of them)")
    check_folder(args.out, "--out")
    if args.campaign is not None:
        paths = _campaign(args.campaign, args.out)
    else:
        from reactionless.figures import draw_figures
        from reactionless.planfile import read_plan

        paths = draw_figures(read_plan(args.plan), args.out)
    if not args.quiet:
        for p in paths:
            print(f"wrote {p}")
    return EXIT_OK


def _campaign(path: str, out: str) -> list:
    from reactionless.errors import ReactionlessError
    from reactionless.figures_campaign import campaign_rows, draw_campaign_figures

    rows = campaign_rows(path)
    paths = draw_campaign_figures(rows, out)
    if not paths:
        raise ReactionlessError(
            f"{path}: no ablation pair with stored profiles (runs of one scenario and seed "
            "with and without direction_criterion, or with mu_min > 0 and mu_min = 0, in "
            "experiments with profiles = true)"
        )
    return paths
