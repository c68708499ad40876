"""Memory of the connect chains that ended short of the goal (option ``connect_repeat_radius``).

A connect chain (option ``connect_steps``) integrates the goal-directed law from a new node:
a deterministic flow on the configuration, so chains started from nearby configurations
follow nearby paths and end where the first one ended. On ``hard/depth-opposite`` (seed 1,
``default`` preset) 2,990 of 3,000 iterations were such chains: ten new nodes near the root
each grew a filtered chain that stalled 37 px from the goal and a speed-bounded one of
285-289 steps that ended 19-20 px away against the same joint limit, so only ten random
extensions were ever tried (docs/hard.md).

:class:`ChainMemory` keeps the joint angles of every node of the chains that ended without
reaching the goal radius, one set per chain mode (``"filter"``, ``"scale"``: different laws,
different flows). A chain of a mode does not start from, and stops at, a node whose joint
angles are within ``radius`` [rad] (Euclidean norm over all joints) of a node of an earlier
unsuccessful chain of that mode: it would repeat it. The iterations go to random extensions
instead, which spread the tree until a chain starts from somewhere new.
"""

from __future__ import annotations

import numpy as np

__all__ = ["ChainMemory", "ChainProgress", "STALL_WINDOW"]

#: The window [steps] of the stall rule (option ``connect_stall``, :class:`ChainProgress`).
STALL_WINDOW = 10


class ChainProgress:
    """The stall rule of a connect chain (option ``connect_stall``, share ``f``): the chain has
    stalled once its distance to the goal ``d`` [scaled px] fell by less than ``f d`` over its
    last :data:`STALL_WINDOW` steps. A chain pinned against the ``mu`` wall creeps towards a
    distance it never passes (``hard/depth-opposite`` seeds 1 and 2: 145 -> 16.5 px in 60
    steps, then 15.565 px after 500, ``mu`` falling to ``mu_min`` asymptotically, 3,500 law
    evaluations); an unslowed chain loses 5-10 % per step and a chain slowed by the filter
    more than 2 % per 10 steps as long as it moves. ``f <= 0``: never stalls (``paper``)."""

    def __init__(self, share: float, d0: float):
        self.share = float(share)
        self._d = [float(d0)]

    def stalled(self, d: float) -> bool:
        """Record the chain's next distance ``d`` and say whether the chain has stalled."""
        if self.share <= 0.0:
            return False
        self._d.append(float(d))
        if len(self._d) <= STALL_WINDOW:
            return False
        return self._d[-1 - STALL_WINDOW] - d < self.share * d


class ChainMemory:
    """The joint angles of the nodes of unsuccessful connect chains, per chain mode."""

    def __init__(self, radius: float, n_joints: int):
        self.radius = float(radius)
        self.n = int(n_joints)
        self._rows: dict[str, np.ndarray] = {}
        self._count: dict[str, int] = {}

    @property
    def active(self) -> bool:
        """Whether the rule is on (``radius > 0``)."""
        return self.radius > 0.0

    def repeats(self, q: np.ndarray, mode: str) -> bool:
        """Whether a chain of ``mode`` through configuration ``q`` (nq,) would repeat an earlier
        unsuccessful one: its joint angles are within ``radius`` of one of that chain's nodes.
        Always false when the rule is off."""
        k = self._count.get(mode, 0)
        if not self.active or k == 0:
            return False
        d = self._rows[mode][:k] - np.asarray(q)[-self.n :]
        return bool(np.einsum("ij,ij->i", d, d).min() < self.radius * self.radius)

    def record(self, qs: np.ndarray, mode: str) -> None:
        """Remember the nodes ``qs`` (k, nq) of a chain of ``mode`` that ended short of the goal."""
        if not self.active or len(qs) == 0:
            return
        rows = np.asarray(qs)[:, -self.n :]
        k = self._count.get(mode, 0)
        buf = self._rows.get(mode)
        if buf is None or len(buf) < k + len(rows):
            new = np.zeros((max(64, 2 * (k + len(rows))), self.n))
            if buf is not None:
                new[:k] = buf[:k]
            buf = self._rows[mode] = new
        buf[k : k + len(rows)] = rows
        self._count[mode] = k + len(rows)

    def size(self, mode: str) -> int:
        """How many nodes are remembered for ``mode``."""
        return self._count.get(mode, 0)
