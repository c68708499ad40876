"""Error control on the plan's continuous representation (planner option ``drift_tolerance``).

The planner's nodes are states of the continuous reactionless motion to O(h^4) (RK4, see
:mod:`reactionless.planner.extension`), and the law holds exactly at every sample, but between
two samples the plan file describes the joint motion by a cubic Hermite (docs/plan-file.md),
and the base rotation that motion executes is fourth order in the sample interval too. Where the
motion bends on the scale of the step (near the singularity bound: ``near-singularity`` seed 0,
``mu`` 1.1e5-1.7e5 against ``mu_min`` 1e5) a few intervals rotate the base by 1e-9-1e-8 rad.

Like an ODE solver's tolerance: after a path is found (and settled, or `unsettled`),

1. :func:`path_drift` estimates the executed attitude drift of its samples:
   ``max_k |sum_{i <= k} d_i|`` with ``d_i`` the base rotation of interval ``i``
   (:func:`reactionless.robot.hermite.interval_base_rotations`, two momentum maps per interval,
   no law evaluation), what ``verify`` reports as ``executed_attitude_drift`` (the largest
   rotation of the base from the start over the samples);
2. when it exceeds ``drift_tolerance``, the planner re-integrates the path from the root with
   more substeps (``ImageSpaceRRT._replay``): each edge holds its feature rate (the tree's
   ``zdot``, the settling edges' closed-loop rate included) through the planner's own step
   (:func:`~reactionless.planner.extension.integrate_step`: every constraint re-checked, the
   self-motion climb re-evaluated at every substep, law evaluations counted), as a temporary
   branch of the tree; the replayed end differs from the original by the integration error
   (O(h^4)), so settling then continues from it, closed loop, while it is not at rest
   (``settle_error``, ``settle_joint_velocity``; usually no step at all);
3. re-estimate, doubling up to ``drift_max_substeps`` (or, with ``drift_refine_order = p``,
   choosing the next substeps from the estimate, :func:`next_substeps`); the path with the
   smallest estimate is kept. A replay that breaks a constraint, or whose settling cannot
   finish, ends the refinement with the best valid path so far, and the outcome's reason says
   so.

The plan's samples are then ``dt / substeps`` apart (``time[i] = i dt`` stays uniform); the
stats record ``refined_substeps`` and ``estimated_drift_rad``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from reactionless.planner.options import PlannerOptions
from reactionless.planner.result import Trajectory
from reactionless.planner.tree import Tree
from reactionless.robot import FreeFloatingRobot
from reactionless.robot.hermite import interval_base_rotations

__all__ = ["REFINE_SAFETY", "next_substeps", "path_drift", "refine_path", "replay_path"]

#: The share of ``drift_tolerance`` the substeps chosen from the estimate aim at (option
#: ``drift_refine_order``), as an ODE solver's step-size controller aims below its tolerance.
REFINE_SAFETY = 0.8


def path_drift(robot: FreeFloatingRobot, traj: Trajectory) -> float:
    """Estimated executed attitude drift [rad] of a cubic-Hermite trajectory: the largest
    ``|sum_{i <= k} d_i|`` over the samples (module docstring); 0 for a single sample."""
    if len(traj) < 2:
        return 0.0
    d = interval_base_rotations(
        robot, traj.joint_positions, traj.joint_velocities, traj.joint_velocities_end, traj.dt
    )
    return float(np.linalg.norm(np.cumsum(d, axis=0), axis=1).max())


def next_substeps(
    last: int, n_best: int, estimate: float, tol: float, order: float, top: int
) -> int:
    """The substeps of the next replay of the drift refinement, 0 when none may follow.

    ``last``: the substeps of the last try (the search's at first); ``n_best`` and ``estimate``
    [rad]: the substeps and the estimate of the best path so far; ``tol``: ``drift_tolerance``;
    ``top``: ``drift_max_substeps``. ``order = 0`` (option ``drift_refine_order``): twice
    ``last``, none above ``top`` (1 -> 2 -> 4 -> 8). ``order = p > 0``: the estimate shrinks as
    the sample interval to the power ``p`` (RK4 samples joined by cubic Hermites: 4, measured
    8.3e-10 -> 4.5e-11 rad from 2 to 4 substeps on random-joints), so the fewest substeps that
    bring it to ``REFINE_SAFETY tol``, ``ceil(n_best (estimate / (REFINE_SAFETY tol))^(1/p))``,
    at least ``last + 1`` and at most ``top`` (2 -> 3 where the estimate is within 4x of the
    tolerance: a replay of 3/4 the evaluations of doubling's)."""
    if order <= 0:
        return 2 * last if 2 * last <= top else 0
    if last >= top:
        return 0
    want = math.ceil(n_best * (estimate / (REFINE_SAFETY * tol)) ** (1.0 / order))
    return min(top, max(last + 1, want))


#: ``replay(n)``: the path re-integrated with ``n`` substeps per extension, as the trajectory,
#: the settling steps it added, and ``""``; or ``None``, 0 and why it could not be.
Replay = Callable[[int], tuple[Trajectory | None, int, str]]


def refine_path(
    o: PlannerOptions,
    traj: Trajectory,
    estimate: float,
    robot: FreeFloatingRobot,
    replay: Replay,
) -> tuple[Trajectory, int, float, int, str]:
    """Steps 2-3 of the module docstring for a successful path whose trajectory ``traj`` has
    the estimated drift ``estimate`` [rad]: replay with doubled substeps while the best
    estimate exceeds ``o.drift_tolerance``, up to ``o.drift_max_substeps`` (the next substeps:
    :func:`next_substeps`, option ``drift_refine_order``).

    Returns the best trajectory, its substeps (0: the original kept), its estimate, the
    settling steps its replay added, and a note for the outcome's reason ("" when the
    tolerance is met)."""
    tol, n = o.drift_tolerance, o.substeps
    best: tuple[Trajectory, int, float, int] = (traj, 0, estimate, 0)
    if tol <= 0 or estimate <= tol:
        return (*best, "")
    note = ""
    while best[2] > tol:
        n = next_substeps(
            n, best[1] or o.substeps, best[2], tol, o.drift_refine_order, o.drift_max_substeps
        )
        if n == 0:
            break
        t, extra, why = replay(n)
        if t is None:
            note = why
            break
        d = path_drift(robot, t)
        if d < best[2]:
            best = (t, n, d, extra)
    if best[2] > tol:
        what = f"{best[1]} substeps" if best[1] else "the original substeps"
        note = (note + "; " if note else "") + (
            f"executed-drift estimate {best[2]:.2g} rad above drift_tolerance {tol:g} rad"
            f" (kept {what})"
        )
    return (*best, note)


def replay_path(
    rrt: Any, tree: Tree, path: np.ndarray, S: np.ndarray, settle: int, n: int, settled: bool
):
    """Step 2 of the module docstring for the planner ``rrt`` (an
    :class:`~reactionless.planner.rrt.ImageSpaceRRT` that has just found ``path``, node indices
    from the root, whose last ``settle`` edges are settling): re-integrate it with ``n``
    substeps per extension, each edge holding its node's feature rate (``zdot``), through the
    planner's own step and node bookkeeping (every constraint, the climb at every substep, the
    view-keeping motion on the settling edges as its ``_settle`` adds it, law evaluations
    counted), as a temporary branch of the tree; then settle on from its end while it is not
    at rest, within the plan's budget. ``settled``: the found path ends at rest (status
    ``success``); for an ``unsettled`` one (the best partial result) a replay whose settling
    stops early too is taken when it ends within the goal radius. Returns the trajectory, its
    extra settling steps and ``""``, or ``None``, 0 and why. The tree and the planner are left
    as they were."""
    o, size, viewed = rrt.options, tree.size, rrt._viewed
    rrt.options, rrt._substeps, rrt._viewed = replace(o, substeps=n), {}, set()
    first_settle = len(path) - settle  # index in path of the first settling edge's end
    try:
        node, why, counters = int(path[0]), "", {"settle": 0}
        st = rrt.system.evaluate(tree.q[node], tree.z[node] / S) if settle else None
        for k in range(1, len(path)):
            cut = rrt._budget_cut()
            if cut:
                why = "interrupted" if cut == "stop" else "cut by the time budget"
                break
            zdot, climb = tree.zdot[int(path[k])], tree.climb[node] if rrt._climbs else None
            at = rrt._climb if rrt._climbs else None
            rrt._view_used = False
            if k >= first_settle and o.settle_view_band > 0:  # as _settle's extensions
                view = rrt._view(st)
                climb = view if climb is None else (climb if view is None else climb + view)
                at = rrt._settle_extra
            step = rrt._step(
                tree.q[node], tree.J_r[node], tree.B_r[node], zdot / S, tree.z[node] / S, climb, at
            )
            if not step.ok:
                why = f"broke the {step.cause.replace('_', ' ')} constraint"
                break
            node, st = rrt._add(tree, node, zdot, step, S), step.end.state
        if not why and o.settle:
            node, why = rrt._settle(tree, node, rrt._z_d, S, counters)
            if why and not settled and "interrupted" not in why and _within(rrt, tree, node):
                why = ""  # stopped early like the found path's own settling
        elif not why and not _within(rrt, tree, node):
            why = "ends outside the goal radius"
        if why:
            return None, 0, f"the replay at {n} substeps: {why}"
        extra = counters["settle"]
        return rrt._trajectory(tree, node, S, settle + extra), extra, ""
    finally:
        rrt.options, rrt._substeps, rrt._viewed, rrt._last = o, {}, viewed, (-1, None)
        tree.size = size


def _within(rrt: Any, tree: Tree, node: int) -> bool:
    """Whether ``node``'s features are within the goal radius (option ``radius``)."""
    return float(np.linalg.norm(tree.z[node] - rrt._z_d)) < rrt.options.radius
