"""Goal nodes whose settling cannot finish (option ``settle_retries``).

The search ends at the first node within the goal radius, and settling (DESIGN §5) then runs
the goal-directed law on to rest. The image fixes the configuration only up to a self-motion
(``planner/steering.py``), so a goal node can lie on a branch of configurations from which
the law cannot come to rest: on ``hard/depth-opposite`` (``default`` preset with
``connect_repeat_radius = 0.05``, seeds 7 and 11) the goal node has arm 1's camera-roll joint
at -2.2 rad (the goal configuration's is 0.0035; arm 1's joint 5 compensates) and ``mu`` near
the ``mu_min`` wall; the error left (0.98 scaled px, mostly camera 1's area against its corner
offset) lies along a weak direction that the law closes by turning the roll joint at
0.04-0.05 rad/s, and after 184 (85) settling steps the joint stops 0.002 rad from its -pi
limit, 0.11 (0.10) scaled px from the goal: ``unsettled``. The self-motion cannot keep the
joint off its limit there: its roll component falls from 0.6 to 0.18 on the way, and the ``mu``
climb pushes the other way along the same one-dimensional self-motion. The successful seeds'
goal nodes lie on another branch (seed 0: ``mu`` 2.7e5, every joint >= 1.67 rad from its
limits, at rest after 19 settling steps).

:class:`SettleRetry` lets the search go on instead: a goal node whose settling stops early
at a constraint (or at ``settle_max_steps``; not when the budget cut it) is discarded, at most
``retries`` times. Its settling nodes and the goal node stay in the tree (so the attempt can
still be the plan's result) but are never selected as parents again, the nodes this iteration
added on the way to it are remembered as an unsuccessful connect chain in both modes (option
``connect_repeat_radius``: later chains stop short of that branch instead of following it
again), and its settling steps are taken back from the counters. When the budget runs out
later, the attempt that ended nearest the goal is the result (``unsettled``: the best partial
result, as without the option). ``retries = 0``: the first goal node ends the search (the
paper's Algorithm 1).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from reactionless.planner.tree import Tree

__all__ = ["SettleRetry", "retryable"]


def retryable(note: str) -> bool:
    """Whether settling that stopped with ``note`` (``ImageSpaceRRT._settle``'s reason, ""
    when at rest) stopped at a constraint or at its step limit, not at the plan's budget."""
    return note.startswith("settling stopped by") or note == "settling step limit"


class SettleRetry:
    """The discarded goal attempts of one ``plan()`` call (option ``settle_retries``)."""

    def __init__(self, retries: int):
        self.left = int(retries)
        self._dead: list[np.ndarray] = []  # node indices never to be parents again
        #: the attempt nearest the goal: (goal node, last node, note, iteration, settle steps, d)
        self.fallback: tuple[int, int, str, int, int, float] | None = None

    def ends(
        self,
        rrt: Any,
        tree: Tree,
        first_new: int,
        goal: int,
        settled: tuple[int, str],
        counters: dict,
        iteration: int,
    ) -> bool:
        """Whether the search ends with the goal node ``goal`` whose settling gave ``settled``
        (last node, note), or goes on: then the attempt is discarded (see the module).
        ``first_new``: the tree's size when this iteration began; ``counters``: the plan's
        (its ``"settle"`` count loses the attempt's steps); ``rrt``: the planner (its chain
        memory and options)."""
        last, note = settled
        if self.left <= 0 or not retryable(note):
            return True
        self.left -= 1
        path = tree.path_to(last)
        steps = counters["settle"]
        counters["settle"] = 0  # settling happens only here: every step counted was this one's
        d = float(np.linalg.norm(tree.z[last] - rrt._z_d))
        if self.fallback is None or d < self.fallback[5]:
            self.fallback = (goal, last, note, iteration, steps, d)
        new = path[path >= first_new]  # this iteration's nodes up to the goal, and settling's
        self._dead.append(new)
        for mode in ("filter", "scale"):
            rrt._chains.record(tree.q[new], mode)
        return False

    def exclude(self, tree: Tree, goal_exclude: np.ndarray | None) -> np.ndarray | None:
        """The parent selection's ``exclude`` mask: ``goal_exclude`` (the goal-extension limit
        of a goal iteration, or ``None``) and the discarded attempts' nodes."""
        if not self._dead:
            return goal_exclude
        mask = np.zeros(tree.size, dtype=bool) if goal_exclude is None else goal_exclude.copy()
        mask[np.concatenate(self._dead)] = True
        return mask

    def restore(self, counters: dict) -> tuple[int, int, str, int]:
        """The fallback attempt (goal node, last node, note, iteration) for the result, its
        settling steps put back into ``counters``."""
        assert self.fallback is not None
        goal, last, note, iteration, steps, _ = self.fallback
        counters["settle"] = steps
        return goal, last, note, iteration
