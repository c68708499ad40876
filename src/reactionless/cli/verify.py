"""``reactionless verify PLAN``: re-check a plan file from the file alone."""

from __future__ import annotations

import argparse
import json

from reactionless.cli.common import EXIT_FAILURE, EXIT_OK


def register(sub) -> None:
    v = sub.add_parser(
        "verify",
        help="re-check a plan file from the file alone",
        description="Rebuild the robot from the stored URDF and re-check momentum, "
        "base rotation, features, limits, field of view and integration at every "
        "sample. Exit 0 only when every check holds.",
    )
    v.add_argument("plan", help="plan file (.npz)")
    v.add_argument("--json", action="store_true", help="print one JSON object")
    v.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from reactionless.planfile import read_plan
    from reactionless.verify import verify_plan

    verdict = verify_plan(read_plan(args.plan))
    if args.json:
        print(json.dumps(verdict.to_dict()))
    else:
        print(f"plan {args.plan}: outcome {verdict.status}")
        print(f"{'check':<27} {'value':>11} {'threshold':>11}  {'unit':<18} result  detail")
        for c in verdict.checks:
            print(
                f"{c.name:<27} {c.value:>11.3g} {c.threshold:>11.3g}  {c.unit:<18} "
                f"{'ok' if c.passed else 'FAIL':<6}  {c.detail}"
            )
        print("all checks hold" if verdict.passed else "verification FAILED")
    return EXIT_OK if verdict.passed else EXIT_FAILURE
