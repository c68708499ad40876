"""The found path as the plan's samples: backtracking through the tree (``ImageSpaceRRT``)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from reactionless.planner.result import Trajectory
from reactionless.planner.tree import Tree
from reactionless.servo import reactionless_velocity

__all__ = ["lay_out"]


def lay_out(rrt: Any, tree: Tree, last: int, S: np.ndarray, settle_steps: int) -> Trajectory:
    """Backtrack from ``last`` to the root of ``tree`` and lay out the samples of the planner
    ``rrt`` (an :class:`~reactionless.planner.rrt.ImageSpaceRRT`): ``settle_steps`` of the
    path's last edges are settling, ``S`` (m,) the feature scale. With one substep an edge's
    sample is its node with the law's velocities at both ends [rad/s] (plus the climb's); with
    substeps, each edge emits the substeps kept when it was integrated (``rrt._substeps``, the
    drift refinement's replay included). Times ``i dt / substeps`` [s], uniform."""
    path = tree.path_to(last)
    n = rrt.options.substeps
    robot = rrt.system.robot
    qs, vs, ves, zdots, mus = (
        [tree.q[path[0]].copy()],
        [np.zeros(robot.nv)],
        [np.zeros(robot.nv)],
        [tree.zdot[path[0]]],
        [tree.mu[path[0]]],
    )
    for row in range(1, len(path)):
        i, p = path[row], tree.parent[path[row]]
        sdot = tree.zdot[i] / S
        steps: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray, float | None]]
        climb = tree.climb[p] if rrt._climbs else None
        if n == 1 and int(i) not in rrt._viewed:
            v = reactionless_velocity(tree.J_r[p], tree.B_r[p], sdot)
            v = v if climb is None else v + climb
            if rrt.options.integrator == "euler":
                v_end = v
            else:
                v_end = reactionless_velocity(tree.J_r[i], tree.B_r[i], sdot)
                if climb is not None:
                    v_end = v_end + tree.climb[i]
            steps = [(tree.q[i], v, v_end, None)]
        else:  # the substeps kept at the extension (or by the drift refinement's replay)
            steps = rrt._substeps[int(i)]
        for q, v, v_end, mu in steps:
            qs.append(np.array(q))
            vs.append(v)
            ves.append(v_end)
            zdots.append(tree.zdot[i])
            mus.append(tree.mu[i] if mu is None else mu)  # a kept last row: the node's mu
    q = np.array(qs)
    N = len(q)
    features = rrt.system.features_along(q)
    return Trajectory(
        time=np.arange(N) * (rrt.options.dt / n),
        q=q,
        v=np.array(vs),
        features=features,
        feature_velocities=np.array(zdots) / S,
        mu=np.array(mus),
        settle_from=N - settle_steps * n,
        v_end=np.array(ves),
    )
