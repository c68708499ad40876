"""Test-only brute-force reference of the parent selection (eqs. 1-2), written from the paper and
independent of :class:`reactionless.planner.criteria.ParentSelector` (which the planner runs and
the tests compare with this)."""

from __future__ import annotations

import numpy as np

from reactionless.planner.criteria import ParentChoice

__all__ = ["direction_mask", "select_parent"]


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
