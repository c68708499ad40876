"""Parent selection: the direction criterion (eq. 1) and the distance criterion (eq. 2).

A node ``i`` with parent ``g`` is a candidate for the random goal ``s_r`` when the angle between
``d_r = s_r - s_i`` and ``d_p = s_i - s_g`` is at most ``alpha`` (eq. 1). The root has no
parent and zero velocity: it is always a candidate. Among the candidates the parent is the node
nearest to ``s_r`` (eq. 2). Both are vectorised over the whole tree; distances are in scaled
feature units.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

__all__ = ["ParentChoice", "ParentSelector"]


class ParentChoice(NamedTuple):
    node: int  # chosen parent, -1 when no node is admissible
    root_only: bool  # the direction criterion left only the root as a candidate


class ParentSelector:
    """Exact eqs. 1-2 parent selection over a growing :class:`~reactionless.planner.tree.Tree`,
    in time nearly flat in its size.

    The answer is the nearest admissible node (tests/reference_criteria.py holds a brute-force
    reference that the tests compare it with). Each node's heading
    ``u_i = d_p / |d_p|`` and ``c_i = u_i . s_i`` are stored once, so the cone test of eq. 1 for
    every node is one matrix-vector product: ``u_i . (s_r - s_i) = u_i . s_r - c_i >=
    cos(alpha) |s_r - s_i|``. Small trees are scanned in one vectorised pass; past ``kd_min``
    nodes a k-d tree (``scipy.spatial.cKDTree``) indexes the bulk and is rebuilt every ``tail``
    insertions, the recent tail is scanned, and the k nearest indexed nodes are tested, k growing
    until an admissible one is found or none can be nearer than the best so far.
    """

    def __init__(self, tail: int = 4096, kd_min: int = 8192):
        self.tail = tail
        self.kd_min = kd_min
        self._kd: Any = None
        self._n_indexed = 0

    @staticmethod
    def _mask(tree, idx, z_r, dist2, cos_alpha, exclude) -> np.ndarray:
        """Admissible among nodes ``idx`` (a slice or index array) with distances ``dist2``."""
        if cos_alpha is None:
            ok = np.ones(len(dist2), dtype=bool)
        else:
            dot = tree.u[idx] @ z_r - tree.uc[idx]
            ok = (dot >= cos_alpha * np.sqrt(dist2)) | tree.free[idx]
        if exclude is not None:
            ok &= ~exclude[idx]
        return ok

    def select(
        self,
        tree,
        n: int,
        z_r: np.ndarray,
        cos_alpha: float | None,
        exclude: np.ndarray | None = None,
    ) -> ParentChoice:
        """Parent for the goal ``z_r`` among the tree's nodes ``0 .. n-1``: the nearest node
        (eq. 2) passing eq. 1 (``cos_alpha=None``: no criterion) and not excluded (``exclude``:
        a boolean array over at least ``n`` nodes). ``node == -1`` when none is admissible."""
        if n - self._n_indexed > self.tail and n >= self.kd_min:
            from scipy.spatial import cKDTree

            self._kd = cKDTree(tree.z[:n].copy(), balanced_tree=False, compact_nodes=False)
            self._n_indexed = n
        m = self._n_indexed if self._kd is not None else 0
        # the tail (or the whole tree while it is small): one vectorised pass
        sl = slice(m, n)
        d = tree.z[sl] - z_r
        dist2 = np.einsum("ij,ij->i", d, d)
        ok = self._mask(tree, sl, z_r, dist2, cos_alpha, exclude)
        best, best_d2 = -1, np.inf
        if ok.any():
            j = int(np.argmin(np.where(ok, dist2, np.inf)))
            best, best_d2 = m + j, float(dist2[j])
        if m:
            k = 8
            while True:
                kk = min(k, m)
                dist, idx = self._kd.query(z_r, k=kk)
                dist, idx = np.atleast_1d(dist), np.atleast_1d(idx)
                ok_k = self._mask(tree, idx, z_r, dist * dist, cos_alpha, exclude)
                if ok_k.any():
                    j = int(np.argmax(ok_k))  # nearest admissible among the k nearest
                    dj2 = float(dist[j] ** 2)
                    if dj2 < best_d2 or (dj2 == best_d2 and idx[j] < best):
                        best, best_d2 = int(idx[j]), dj2
                    break
                if kk == m or dist[-1] ** 2 > best_d2:
                    break
                k *= 8
        if best < 0:
            return ParentChoice(-1, False)
        root_only = False
        if cos_alpha is not None and tree.parent[best] < 0:
            # the root won: "root only" when no other node passes the cone
            d = tree.z[1:n] - z_r
            ok_all = self._mask(
                tree, slice(1, n), z_r, np.einsum("ij,ij->i", d, d), cos_alpha, exclude
            )
            root_only = not bool(ok_all.any())
        return ParentChoice(best, root_only)
