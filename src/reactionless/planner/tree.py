"""The paired feature/configuration tree of Algorithm 1 (``Tree_1`` and ``Tree_2`` in one).

Node ``i`` holds the feature state ``(s_i, s_dot_i)`` (scaled feature units) and the
configuration ``q_i`` that produces it, plus what extending *from* it needs: the reactionless map
``J_r`` (joint rates per unit feature rate, eq. 7) and ``B_r`` (base twist per unit feature rate,
eq. 8), evaluated once when the node is created.

Storage: what parent selection scans (features, headings, parents, flags) lives in contiguous
arrays that grow by doubling; the heavy per-node payload (configuration, maps, rates) lives in
fixed blocks of ``BLOCK`` nodes, so growing never copies it and the slack is at most one block.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["Tree", "BLOCK", "mu_drop", "rate_growth", "drop_bound"]

#: Nodes per payload block.
BLOCK = 4096


class _Blocked:
    """A growable (N, *shape) float array stored in blocks; indexable by int, slice or array."""

    def __init__(self, shape: tuple[int, ...]):
        self.shape = shape
        self.blocks: list[np.ndarray] = []

    def ensure(self, n: int) -> None:
        while len(self.blocks) * BLOCK < n:
            self.blocks.append(np.zeros((BLOCK, *self.shape)))

    def __setitem__(self, i: int, value) -> None:
        self.blocks[i // BLOCK][i % BLOCK] = value

    def __getitem__(self, i):
        if isinstance(i, int | np.integer):
            return self.blocks[i // BLOCK][i % BLOCK]
        if isinstance(i, slice):
            start, stop, _ = i.indices(len(self.blocks) * BLOCK)
            i = np.arange(start, stop)
        i = np.asarray(i, dtype=np.int64)
        out = np.empty((len(i), *self.shape))
        for b in np.unique(i // BLOCK):
            sel = (i // BLOCK) == b
            out[sel] = self.blocks[b][i[sel] % BLOCK]
        return out

    @property
    def nbytes(self) -> int:
        return sum(b.nbytes for b in self.blocks)


class Tree:
    """Growable tree of paired feature / configuration nodes. ``parent[0] == -1`` (the root)."""

    z: np.ndarray
    u: np.ndarray
    uc: np.ndarray
    parent: np.ndarray
    goal_ext: np.ndarray
    free: np.ndarray

    def __init__(self, n_features: int, nq: int, n_joints: int, capacity: int = 1024):
        self.m, self.nq, self.n = n_features, nq, n_joints
        self.size = 0
        self._cap = 0
        self._alloc(max(16, capacity))
        m, n = n_features, n_joints
        self.zdot = _Blocked((m,))  # feature rates [scaled px/s]
        self.q = _Blocked((nq,))  # configuration
        self.J_r = _Blocked((n, m))  # joint rates [rad/s] per unit raw feature rate
        self.B_r = _Blocked((6, m))  # base twist (base frame) per unit raw feature rate
        self.mu = _Blocked(())  # singularity index at q
        self.drift = _Blocked(())  # |integrated - measured| features at the node [scaled px]
        self.climb = _Blocked((nq - 1,))  # self-motion velocity added to extensions from it
        # the base rotation [rad] the plan's cubic Hermite executes from the root to the node
        # (summed along its path; zero unless the planner tracks it: option drift_step_share)
        self.rotation = _Blocked((3,))

    def _alloc(self, cap: int) -> None:
        m = self.m
        shapes = {
            "z": ((cap, m), float),  # features [scaled px]
            "u": ((cap, m), float),  # unit heading (s_i - s_parent) / |.|, zero for the root
            "uc": ((cap,), float),  # u_i . s_i (for the vectorised cone test of eq. 1)
            "parent": ((cap,), np.int64),
            "goal_ext": ((cap,), np.int32),  # goal-biased extensions parented so far
            "free": ((cap,), np.bool_),  # no heading (the root): always a cone candidate
        }
        for name, (shape, dtype) in shapes.items():
            new: np.ndarray = np.zeros(shape, dtype=dtype)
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
        climb: np.ndarray | None = None,
        rotation: np.ndarray | None = None,
    ) -> int:
        """Append a node and return its index. ``rotation`` (3,) [rad]: the base rotation the
        step from ``parent`` executes (its :attr:`~reactionless.planner.extension.Step.rotation`),
        added to the parent's to give the node's ``rotation`` (from the root)."""
        if self.size == self._cap:
            self._alloc(2 * self._cap)
        i = self.size
        for arr in self._payload():
            arr.ensure(i + 1)
        self.z[i] = z
        self.zdot[i] = zdot
        self.q[i] = q
        self.J_r[i] = J_r
        self.B_r[i] = B_r
        self.mu[i] = mu
        self.drift[i] = drift
        self.climb[i] = 0.0 if climb is None else climb
        self.rotation[i] = 0.0 if parent < 0 else self.rotation[parent]
        if rotation is not None:
            self.rotation[i] = self.rotation[i] + rotation
        self.parent[i] = parent
        self.goal_ext[i] = 0
        d_p = z - self.z[parent] if parent >= 0 else np.zeros_like(z)
        nd = float(np.sqrt(d_p @ d_p))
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
        """Memory held per node [bytes] (allocated storage divided by the nodes held)."""
        flat = sum(getattr(self, k).nbytes for k in ("z", "u", "uc", "parent", "goal_ext", "free"))
        blocked = sum(a.nbytes for a in self._payload())
        return (flat + blocked) / max(1, self.size)

    def _payload(self) -> tuple[_Blocked, ...]:
        """The blocked per-node arrays."""
        return (
            *(self.zdot, self.q, self.J_r, self.B_r, self.mu, self.drift, self.climb),
            self.rotation,
        )

    def export(self, release: bool = False) -> dict[str, np.ndarray]:
        """The tree as plain arrays (for plan files and plots). With ``release`` the tree gives
        its storage up as it goes (for the last use of a tree: the peak stays near its size)."""
        k = self.size
        if release:
            self.J_r.blocks.clear()
            self.B_r.blocks.clear()
            self.drift.blocks.clear()
            self.climb.blocks.clear()
            self.rotation.blocks.clear()
        out = {"tree_parent": self.parent[:k], "tree_features": self.z[:k]}
        for key, arr in (
            ("tree_feature_velocities", self.zdot),
            ("tree_q", self.q),
            ("tree_mu", self.mu),
        ):
            out[key] = arr[:k]
            if release:
                arr.blocks.clear()
        if not release:
            out["tree_parent"] = out["tree_parent"].copy()
            out["tree_features"] = out["tree_features"].copy()
        return out


def rate_growth(tree: Tree, p: int, S: np.ndarray) -> float:
    """How much the joint-rate norm of the reactionless law grew along the step that made node
    ``p`` (its feature rate held, eq. 7): ``|J_r(p) s_dot_p| / |J_r(parent) s_dot_p|``, at
    least 1 (1 at the root). The next step from ``p`` grows about as much; option
    ``growth_exponent`` lowers the weak-direction filter's bound by this ratio to that power."""
    g = int(tree.parent[p])
    if g < 0:
        return 1.0
    sdot = tree.zdot[p] / S
    a = float(np.linalg.norm(tree.J_r[g] @ sdot))
    b = float(np.linalg.norm(tree.J_r[p] @ sdot))
    return b / a if a > 0.0 and b > a else 1.0


def mu_drop(tree: Tree, p: int, mu_min: float) -> float:
    """The share of its margin above ``mu_min`` that node ``p``'s ``mu`` lost along the step that
    made it: ``(mu(parent) - mu(p)) / (mu(p) - mu_min)``, 0 where ``mu`` rose (and at the root).
    Option ``mu_drop_limit`` slows the next step where this is large."""
    g = int(tree.parent[p])
    if g < 0:
        return 0.0
    drop = float(tree.mu[g] - tree.mu[p])
    margin = float(tree.mu[p]) - mu_min
    if drop <= 0.0:
        return 0.0
    return drop / margin if margin > 0.0 else math.inf


def drop_bound(
    tree: Tree, p: int, S: np.ndarray, mu_min: float, limit: float, regrowth: float, slowed: bool
) -> float:
    """The bound [rad/s] that ``mu``'s fall puts on the weak-direction filter for steps from node
    ``p`` (``inf``: none). ``rate`` is the joint-rate norm of the step that made ``p``. Where that
    step lost a share ``drop`` (:func:`mu_drop`) of the margin above ``mu_min`` larger than
    ``limit`` (option ``mu_drop_limit``), ``rate limit / drop``; else, where that step was itself
    ``slowed`` (its bound lowered by this function), ``rate regrowth`` (option
    ``mu_drop_regrowth``, 0: no such cap): the rate recovers by a bounded factor per step."""
    g = int(tree.parent[p])
    if limit <= 0 or g < 0:
        return math.inf
    rate = float(np.linalg.norm(tree.J_r[g] @ (tree.zdot[p] / S)))
    drop = mu_drop(tree, p, mu_min)
    if drop > limit:  # the parent step's joint rate, scaled to the limit
        return rate * limit / drop
    if slowed and regrowth > 0:
        return rate * regrowth
    return math.inf
