"""Parent selection: the direction criterion (eq. 1) and the distance criterion (eq. 2).

A node ``i`` with parent ``g`` is a candidate for the random goal ``s_r`` when the angle between
``d_r = s_r - s_i`` and ``d_p = s_i - s_g`` is at most ``alpha`` (eq. 1). The root has no
parent and zero velocity: it is always a candidate. Among the candidates the parent is the node
nearest to ``s_r`` (eq. 2). Both are vectorised over the whole tree; distances are in scaled
feature units.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["ParentChoice", "select_parent", "direction_mask"]


class ParentChoice(NamedTuple):
    index: int  # chosen parent, -1 when no node is admissible
    root_only: bool  # the direction criterion left only the root as a candidate


def direction_mask(
    z: np.ndarray, parent: np.ndarray, z_r: np.ndarray, cos_alpha: float
) -> np.ndarray:
    """Boolean mask of the nodes satisfying eq. 1 for the goal ``z_r``.

    ``z`` (N, m) node features, ``parent`` (N,) parent indices (-1 for the root). Nodes whose
    ``d_p`` or ``d_r`` is zero count as candidates (no heading to respect, or already there).
    """
    d_r = z_r - z
    d_p = z - z[np.maximum(parent, 0)]
    dot = np.einsum("ij,ij->i", d_r, d_p)
    nr = np.einsum("ij,ij->i", d_r, d_r)
    npp = np.einsum("ij,ij->i", d_p, d_p)
    # cos(angle) >= cos(alpha)  <=>  dot >= cos(alpha) |d_r| |d_p|  (no division, no NaN)
    ok = dot >= cos_alpha * np.sqrt(nr * npp)
    ok |= npp == 0.0
    ok[parent < 0] = True
    return ok


def select_parent(
    z: np.ndarray,
    parent: np.ndarray,
    z_r: np.ndarray,
    cos_alpha: float | None,
    exclude: np.ndarray | None = None,
) -> ParentChoice:
    """Nearest node to ``z_r`` among those passing eq. 1 (``cos_alpha=None``: no criterion) and
    not excluded (``exclude`` boolean mask)."""
    d = z_r - z
    dist2 = np.einsum("ij,ij->i", d, d)
    if cos_alpha is not None:
        mask = direction_mask(z, parent, z_r, cos_alpha)
    else:
        mask = np.ones(len(z), dtype=bool)
    if exclude is not None:
        mask &= ~exclude
    n_cand = int(np.count_nonzero(mask))
    if n_cand == 0:
        return ParentChoice(-1, False)
    dist2 = np.where(mask, dist2, np.inf)
    i = int(np.argmin(dist2))
    root_only = cos_alpha is not None and n_cand == 1 and parent[i] < 0
    return ParentChoice(i, bool(root_only))
