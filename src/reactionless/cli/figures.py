"""``reactionless figures PLAN``: draw the paper's figures from a plan file."""

from __future__ import annotations

import argparse

from reactionless.cli.common import EXIT_OK, check_folder


def register(sub) -> None:
    f = sub.add_parser(
        "figures",
        help="draw the paper's figures from a plan file",
        description="Draw Figs. 3, 4a-d, 5a, 5c, 6 and 7b of the paper as PNGs.",
    )
    f.add_argument("plan", help="plan file (.npz)")
    f.add_argument("--out", default="figures", help="output folder (default figures/)")
    f.add_argument("--quiet", action="store_true", help="do not list the files written")
    f.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from reactionless.figures import draw_figures
    from reactionless.planfile import read_plan

    check_folder(args.out, "--out")
    paths = draw_figures(read_plan(args.plan), args.out)
    if not args.quiet:
        for p in paths:
            print(p)
    return EXIT_OK
