"""Plan the built-in symmetric scenario from Python, write the plan file, re-check it.

    python examples/plan_and_verify.py [OUT.npz]

The same as ``reactionless plan && reactionless verify plan.npz``, through the library.
"""

from __future__ import annotations

import sys

import reactionless as rl
from reactionless.metrics import plan_summary
from reactionless.planfile import read_plan, write_plan
from reactionless.verify import verify_plan


def main(out: str = "plan.npz") -> int:
    sc = rl.load_scenario("symmetric")  # or a path to your own TOML file
    result = rl.ImageSpaceRRT(sc.system(), sc.options).plan(sc.q_init, sc.desired_features, seed=0)
    summary = plan_summary(result, sc.robot.arm_joints, len(sc.mounts))
    print(
        f"{result.outcome.status}: {result.stats.nodes} nodes, "
        f"base reaction {summary['total_base_reaction_rad']:.2e} rad, "
        f"final error {max(summary['final_feature_error_px']):.3f} px"
    )
    write_plan(out, result, sc.robot, sc.mounts, sc.options, sc.data)
    verdict = verify_plan(read_plan(out))
    failed = [c.name for c in verdict.checks if not c.passed]
    print("verified" if verdict.passed else f"verification failed: {failed}")
    return 0 if (result.success and verdict.passed) else 1


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
