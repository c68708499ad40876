"""Flying a plan (issue 11): the plan's robot in MuJoCo under joint torques, cameras rendering
images, features measured from them, open or closed loop (docs/execution.md).

Needs the ``[sim]`` extra (``mujoco``); importing this package does not import MuJoCo.
"""

from reactionless.execution.file import EXECUTION_FORMAT, write_execution
from reactionless.execution.mjmodel import build_mujoco, check_physical
from reactionless.execution.reference import FreeFloatingInverseDynamics, HermiteReference
from reactionless.execution.run import (
    LIMITS,
    ExecutionOptions,
    ExecutionResult,
    execute_plan,
    plan_system,
)

__all__ = [
    "EXECUTION_FORMAT",
    "LIMITS",
    "ExecutionOptions",
    "ExecutionResult",
    "FreeFloatingInverseDynamics",
    "HermiteReference",
    "build_mujoco",
    "check_physical",
    "execute_plan",
    "plan_system",
    "write_execution",
]
