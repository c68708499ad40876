"""The unplanned reactionless servo breaks the singularity bound where the planner does not.

    python examples/direct_servo_vs_planner.py

Scenario ``near-singularity`` (docs/scenarios.md): the direct servo stops when ``mu`` falls
below 1e5; the image-space RRT keeps ``mu >= 1e5`` all the way and reaches the goal.
"""

from __future__ import annotations

import math
import sys
from dataclasses import replace

import reactionless as rl
from reactionless.planner import DirectServo


def main() -> int:
    sc = rl.load_scenario("near-singularity")
    direct = DirectServo(sc.system(), sc.options).run(sc.q_init, sc.desired_features)
    print(f"direct servo: {direct.outcome.status}: {direct.outcome.reason}")
    opts = replace(sc.options, time_limit=math.inf)  # the iteration budget decides, not the load
    plan = rl.ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
    print(
        f"planner:      {plan.outcome.status}: {plan.outcome.reason}; "
        f"min mu on the path {plan.trajectory.mu.min():.3g} (kg m^2)^3"
    )
    return 0 if (plan.success and not direct.success) else 1


if __name__ == "__main__":
    sys.exit(main())
