"""Speed control from the executed-drift estimate (planner option ``drift_step_share``).

The drift refinement (:mod:`reactionless.planner.refine`) is global: when the found path's
executed-drift estimate ``max_k |sum_{i <= k} d_i|`` exceeds ``drift_tolerance``, the whole
path is re-integrated with more substeps, since the plan's samples are uniform in time. On
``hard/roll90-both`` that replay is ~60 % of the plan's law evaluations for an estimate only
1.2x the tolerance (seeds 0-4: 5.8-6.2e-10 rad at 2 substeps against 5e-10): the greedy
connect chain's first ~50 edges each rotate the base by ~1.9e-11 rad in the same sense (their
joint rates grow ~50 % within every step as the weak directions turn, 0.083 -> 0.123 rad/s,
and the cubic Hermite's error sweeps a consistent area), while the later edges partly undo it.

Like an ODE solver's step-size controller, this module acts where the error is made, on the
edge itself: the tree keeps each node's base rotation from the root (``Tree.rotation``, the
sum of the substeps' :func:`~reactionless.robot.hermite.interval_base_rotation`, already
computed for ``max_edge_rotation``; no law evaluation), and where the step that made the
parent raised the estimate's norm ``|rotation|`` by more than ``target`` [rad]
(``drift_step_share * drift_tolerance``), the weak-direction filter's bound for the next step
(option ``max_joint_rate``) becomes that step's joint rate times
``(target / growth)^(1 / DRIFT_SPEED_ORDER)``, at least ``DRIFT_SPEED_FLOOR`` times
``max_joint_rate``. Only growth of the norm counts: an edge that
turns the base back (or sideways) is not slowed. Nor is an edge whose self-motion (the climb,
``mu_climb``, ``clearance_climb``: not bounded by the filter) moved the joints faster than the
law's rate, where the bound is no lever, nor a settling step (the planner passes no target
there): settling's rates decay to rest by design, and where its edges drift they climb off
the ``mu`` wall (``hard/depth-opposite`` seed 2: 3.3e-10 rad in one settling edge; slowing the
settling's law made it 11-14 steps longer and its estimate 2e-9 rad, 4x larger). The samples
stay uniform in time (no change of the plan file); the refinement stays the error control
behind it.
"""

from __future__ import annotations

import math

import numpy as np

from reactionless.planner.options import PlannerOptions
from reactionless.planner.tree import Tree

__all__ = ["DRIFT_SPEED_FLOOR", "DRIFT_SPEED_ORDER", "drift_bound", "rotation_growth"]

#: How the base rotation of one step of fixed length grows with the joint rate: the cubic
#: Hermite's error is ``O(h^4 |theta''''|)`` with ``theta'''' ~ |theta_dot|^4`` under a held
#: feature rate (the map's change along the motion scales with the rate), and the base rotation
#: is that error against the rate, so ``|d| ~ h^5 |theta_dot|^5``.
DRIFT_SPEED_ORDER = 5.0

#: The least bound the speed control sets, as a share of ``max_joint_rate``: like an ODE
#: controller's smallest step, so that a tolerance no speed can meet (or one far below the
#: path's edges) slows the search at most 2x, and the refinement does the rest.
DRIFT_SPEED_FLOOR = 0.5


def rotation_growth(tree: Tree, p: int) -> float:
    """How much the step that made node ``p`` raised the norm of the base rotation from the
    root, ``|rotation(p)| - |rotation(parent)|`` [rad] (negative where it turned the base back;
    0 at the root)."""
    g = int(tree.parent[p])
    if g < 0:
        return 0.0
    a, b = tree.rotation[g], tree.rotation[p]
    return math.sqrt(float(b @ b)) - math.sqrt(float(a @ a))


def drift_bound(
    tree: Tree, p: int, S: np.ndarray, o: PlannerOptions, settle: bool = False
) -> float:
    """The bound [rad/s] the executed-drift estimate puts on the weak-direction filter for
    steps from node ``p`` under the options ``o`` (``inf``: none; module docstring). The target
    [rad], the growth of ``|rotation|`` one step may make, is ``o.drift_step_share *
    o.drift_tolerance`` (0: off; none for a ``settle`` step). Where the step that made ``p``
    grew it by more, its joint rate (``|J_r(parent) s_dot_p|``) times ``(target /
    growth)^(1 / DRIFT_SPEED_ORDER)``, unless that step's climb (the parent's ``climb``) moved
    the joints at least as fast; never below ``DRIFT_SPEED_FLOOR * o.max_joint_rate``."""
    target = 0.0 if settle else o.drift_step_share * o.drift_tolerance
    if target <= 0:
        return math.inf
    growth = rotation_growth(tree, p)
    if growth <= target:
        return math.inf
    g = int(tree.parent[p])
    rate = float(np.linalg.norm(tree.J_r[g] @ (tree.zdot[p] / S)))
    if float(np.linalg.norm(tree.climb[g][6:])) >= rate:  # the self-motion moved it more
        return math.inf
    slowed = rate * (target / growth) ** (1.0 / DRIFT_SPEED_ORDER)
    return max(slowed, DRIFT_SPEED_FLOOR * o.max_joint_rate)
