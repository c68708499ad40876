"""``reactionless scenarios`` (list the shipped ones) and ``reactionless scenario show NAME``."""

from __future__ import annotations

import argparse
import json
import sys

from reactionless.cli.common import EXIT_INPUT, EXIT_OK


def register(sub) -> None:
    s = sub.add_parser(
        "scenarios",
        help="list the shipped scenarios",
        description="List the built-in scenarios (use one with plan --scenario NAME).",
    )
    s.add_argument("--json", action="store_true", help="print a JSON list")
    s.set_defaults(func=run_list)

    sc = sub.add_parser(
        "scenario",
        help="show one scenario as TOML",
        description="Scenario tools. 'scenario show NAME' prints a scenario as "
        "TOML, ready to copy into a file and edit.",
    )
    scs = sc.add_subparsers(dest="scenario_command", metavar="ACTION")
    show = scs.add_parser("show", help="print a scenario as TOML")
    show.add_argument("name", help="built-in scenario name or a .toml path")
    show.set_defaults(func=run_show)

    def scenario_help(_args: argparse.Namespace) -> int:
        sc.print_help()
        return EXIT_INPUT

    sc.set_defaults(func=scenario_help)


def run_list(args: argparse.Namespace) -> int:
    from reactionless.scenario import builtin_scenarios, load_scenario

    rows = []
    for name in builtin_scenarios():
        sc = load_scenario(name)
        rows.append({"name": name, "nature": sc.nature, "description": sc.description})
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        w = max(len(r["name"]) for r in rows)
        for r in rows:
            print(f"{r['name']:<{w}}  {r['description']}")
    return EXIT_OK


def run_show(args: argparse.Namespace) -> int:
    from reactionless.scenario import load_scenario, scenario_text

    load_scenario(args.name)  # validate before showing
    text, _, _ = scenario_text(args.name)
    sys.stdout.write(text)
    return EXIT_OK
