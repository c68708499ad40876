"""The paired feature/configuration tree of Algorithm 1 (``Tree_1`` and ``Tree_2`` in one).

Node ``i`` holds the feature state ``(s_i, s_dot_i)`` (scaled feature units) and the
configuration ``q_i`` that produces it, plus what extending *from* it needs: the reactionless map
``J_r`` (joint rates per unit feature rate, eq. 7) and ``B_r`` (base twist per unit feature rate,
eq. 8), evaluated once when the node is created. Arrays are preallocated and grow by doubling.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Tree"]


class Tree:
    """Growable struct-of-arrays tree. ``parent[0] == -1`` (the root)."""

    def __init__(self, n_features: int, nq: int, n_joints: int, capacity: int = 1024):
        self.m, self.nq, self.n = n_features, nq, n_joints
        self.size = 0
        self._cap = 0
        self._alloc(max(16, capacity))

    def _alloc(self, cap: int) -> None:
        m, nq, n = self.m, self.nq, self.n
        shapes = {
            "z": (cap, m),  # features [scaled px]
            "zdot": (cap, m),  # feature rates [scaled px/s]
            "q": (cap, nq),  # configuration
            "J_r": (cap, n, m),  # joint rates [rad/s] per unit raw feature rate
            "B_r": (cap, 6, m),  # base twist (base frame) per unit raw feature rate
            "mu": (cap,),  # singularity index at q
            "drift": (cap,),  # |integrated - measured| features at the node [scaled px]
            "u": (cap, m),  # unit heading (s_i - s_parent) / |.|, zero for the root
            "uc": (cap,),  # u_i . s_i (for the vectorised cone test of eq. 1)
        }
        for name, shape in shapes.items():
            new = np.zeros(shape)
            if self._cap:
                new[: self.size] = getattr(self, name)[: self.size]
            setattr(self, name, new)
        for name, dtype in (("parent", np.int64), ("goal_ext", np.int32), ("free", np.bool_)):
            new = np.zeros(cap, dtype=dtype)
            if self._cap:
                new[: self.size] = getattr(self, name)[: self.size]
            setattr(self, name, new)
        self._cap = cap

    @property
    def capacity(self) -> int:
        return self._cap

    def add(
        self,
        parent: int,
        z: np.ndarray,
        zdot: np.ndarray,
        q: np.ndarray,
        J_r: np.ndarray,
        B_r: np.ndarray,
        mu: float,
        drift: float = 0.0,
    ) -> int:
        """Append a node and return its index."""
        if self.size == self._cap:
            self._alloc(2 * self._cap)
        i = self.size
        self.z[i] = z
        self.zdot[i] = zdot
        self.q[i] = q
        self.J_r[i] = J_r
        self.B_r[i] = B_r
        self.mu[i] = mu
        self.drift[i] = drift
        self.parent[i] = parent
        self.goal_ext[i] = 0
        d_p = z - self.z[parent] if parent >= 0 else None
        nd = float(np.sqrt(d_p @ d_p)) if d_p is not None else 0.0
        if nd > 0.0:
            self.u[i] = d_p / nd
            self.uc[i] = float(self.u[i] @ self.z[i])
            self.free[i] = False
        else:  # the root, or no heading: always a candidate
            self.u[i] = 0.0
            self.uc[i] = 0.0
            self.free[i] = True
        self.size += 1
        return i

    def path_to(self, i: int) -> np.ndarray:
        """Node indices from the root to node ``i`` (backtracking, Algorithm 1 line 30)."""
        out = []
        while i >= 0:
            out.append(i)
            i = int(self.parent[i])
        return np.array(out[::-1], dtype=np.int64)

    def nbytes_per_node(self) -> float:
        """Memory held per node slot [bytes]."""
        names = (
            "z",
            "zdot",
            "q",
            "J_r",
            "B_r",
            "mu",
            "drift",
            "u",
            "uc",
            "parent",
            "goal_ext",
            "free",
        )
        return sum(getattr(self, k).nbytes for k in names) / self._cap

    def export(self) -> dict[str, np.ndarray]:
        """The tree as plain arrays (for plan files and plots)."""
        k = self.size
        return {
            "tree_parent": self.parent[:k].copy(),
            "tree_features": self.z[:k].copy(),
            "tree_feature_velocities": self.zdot[:k].copy(),
            "tree_q": self.q[:k].copy(),
            "tree_mu": self.mu[:k].copy(),
        }
