"""The reactionless visual-servoing law (paper eqs. 4-7, 9; DESIGN section 4).

Primary task (eq. 4): ``J1 theta_dot = s_dot`` with the modified image Jacobian
``J1 = L_m J_g`` (interaction matrices of both cameras, block-diagonal, times the stacked
generalized Jacobians). Secondary task (eq. 5): ``I~_bm theta_dot = 0`` (no base rotation).
Task priority (eq. 6), with ``P = I - J1^+ J1`` and ``J_s = I~_bm P``:

    theta_dot = J1^+ s_dot - J_s^+ I~_bm J1^+ s_dot

The paper's eq. 7 prints ``+`` before the second term; that contradicts eq. 6 and would double
the base reaction instead of cancelling it. We implement eq. 6.

Singularity index (eq. 9): ``mu = sqrt(det(J_s J_s^T))`` [(kg m^2)^3], the product of the
singular values of ``J_s``.

Fast path (issue 13): where ``A = [J1; I~_bm]`` ((m + 3) x n) has full row rank, both tasks are
met exactly and the task-priority solution is the minimum-norm solution of ``A theta_dot =
[s_dot; 0]`` (it satisfies both rows, and lies in the row space of ``A``: ``J1^+`` spans the
row space of ``J1``, and ``J_s^+`` that of ``J_s = I~_bm P``, within it), so ``J_r`` is the first
``m`` columns of ``A^+``, from ONE QR factorisation (``pinv.qr_pinv``); ``J_s^T = Q_2 R_22`` is
its trailing block, so ``mu = |det R_22|`` (scaled back). Where the conditioning guard refuses
(rank lost or nearly lost), the two truncated SVDs of eq. 6 (``pinv.svd_pinv``, the reference
definition) are used.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from reactionless.errors import NumericalError
from reactionless.servo.kernels import _block_products, _fast_map, _system_law
from reactionless.servo.pinv import PinvPolicy, svd_pinv

__all__ = ["ReactionlessLaw", "ReactionlessMap", "ReactionlessSolution", "modified_image_jacobian"]


def modified_image_jacobian(
    interaction: Sequence[np.ndarray], generalized_jacobians: Sequence[np.ndarray]
) -> np.ndarray:
    """``J1 = L_m J_g`` (m, n) (eq. 4): feature rates [px/s, px^2/s] per joint rate [rad/s].

    ``interaction[k]`` (m_k, 6) maps camera k's twist (camera frame) to its features;
    ``generalized_jacobians[k]`` (6, n) maps joint rates to that twist. ``L_m`` is block-diagonal,
    so the product is the vertical stack of ``L_k J_g,k``.
    """
    if len(interaction) != len(generalized_jacobians):
        raise ValueError("one interaction matrix per camera")
    L = np.concatenate([np.asarray(x, dtype=float).reshape(-1, 6) for x in interaction])
    G = np.concatenate([np.asarray(x, dtype=float).reshape(6, -1) for x in generalized_jacobians])
    return _block_products(L, _row_starts(interaction), G)


def _row_starts(interaction: Sequence[np.ndarray]) -> np.ndarray:
    """Offsets (k + 1,) of each camera's rows in the stacked interaction rows."""
    return np.cumsum([0] + [np.shape(x)[0] for x in interaction]).astype(np.int64)


@dataclass(frozen=True)
class ReactionlessMap:
    """The law as a matrix at one configuration: ``theta_dot = J_r s_dot`` (eq. 7, corrected).

    Attributes:
        J_r: (n, m) joint rates [rad/s] per unit feature rate.
        mu: singularity index (eq. 9) [(kg m^2)^3].
        primary_rank: numerical rank of ``J1``.
        secondary_rank: numerical rank of ``J_s = I~_bm P`` (3 when the law is regular).
    """

    J_r: np.ndarray
    mu: float
    primary_rank: int
    secondary_rank: int

    @property
    def regular(self) -> bool:
        """Both tasks attainable: ``J1`` full row rank and ``J_s`` rank 3."""
        return self.primary_rank == self.J_r.shape[1] and self.secondary_rank == 3


@dataclass(frozen=True)
class ReactionlessSolution:
    """Output of :meth:`ReactionlessLaw.solve`: joint rates ``theta_dot`` (n,) [rad/s] and the
    :class:`ReactionlessMap` that gave them (``mu`` and the ranks are read from it)."""

    theta_dot: np.ndarray
    map: ReactionlessMap

    @property
    def mu(self) -> float:
        """Singularity index (eq. 9) [(kg m^2)^3]."""
        return self.map.mu

    @property
    def primary_rank(self) -> int:
        return self.map.primary_rank

    @property
    def secondary_rank(self) -> int:
        return self.map.secondary_rank


@dataclass(frozen=True)
class ReactionlessLaw:
    """Task-priority reactionless law with a documented pseudo-inverse policy."""

    pinv: PinvPolicy = PinvPolicy()

    def map(self, J1: np.ndarray, coupling_inertia: np.ndarray) -> ReactionlessMap:
        """``J_r = J1^+ - J_s^+ I~_bm J1^+`` (eq. 6 as a matrix) and ``mu`` (eq. 9).

        ``J1`` (m, n), ``coupling_inertia`` = ``I~_bm`` (3, n) [kg m^2]. Raises
        :class:`NumericalError` on non-finite input; never returns NaN.
        """
        Ibm = coupling_inertia
        m = J1.shape[0]
        if self.pinv.damping == 0.0 and 0 < m + Ibm.shape[0] <= J1.shape[1]:
            ok, J_r, mu = _fast_map(
                np.ascontiguousarray(J1, dtype=float),
                np.ascontiguousarray(Ibm, dtype=float),
                *self.pinv.qr_guards,
            )
            if ok:
                # both tasks exact: the first m columns of [J1; I~_bm]^+ (module docstring);
                # every factor finite and well conditioned, so J_r is finite
                return ReactionlessMap(J_r, mu, m, Ibm.shape[0])
        J1_pinv, _, Vr, r1 = svd_pinv(J1, self.pinv)
        Js = Ibm - (Ibm @ Vr.T) @ Vr  # I~_bm (I - J1^+ J1), with J1^+ J1 = Vr^T Vr
        Js_pinv, sig, _, r2 = svd_pinv(Js, self.pinv)
        J_r = J1_pinv - Js_pinv @ (Ibm @ J1_pinv)
        if not np.isfinite(J_r).all():
            raise NumericalError("reactionless law produced non-finite joint rates")
        mu = float(np.prod(sig)) if sig.size == Ibm.shape[0] else 0.0
        return ReactionlessMap(J_r, mu, r1, r2)

    def map_system(
        self,
        L: np.ndarray,
        row_starts: np.ndarray,
        generalized_stack: np.ndarray,
        coupling_inertia: np.ndarray,
        base_map: np.ndarray,
    ) -> tuple[np.ndarray, ReactionlessMap, np.ndarray]:
        """``(J1, map, B_r)`` at one configuration of a system: :func:`modified_image_jacobian`,
        :meth:`map` and the base twist per unit feature rate ``B_r = base_map @ J_r`` (6, m), in
        one compiled call where the fast path applies (the SVD fallback of :meth:`map`
        otherwise). ``L`` (m, 6): the stacked interaction rows of every camera, camera ``k``'s
        rows ``row_starts[k]:row_starts[k + 1]``; ``generalized_stack`` (6k, n): the cameras'
        ``J_g`` stacked (``RobotState.generalized_stack``); ``base_map`` (6, n) as
        ``RobotState.base_map``."""
        Ibm = coupling_inertia
        m = L.shape[0]
        if self.pinv.damping == 0.0 and 0 < m + Ibm.shape[0] <= generalized_stack.shape[1]:
            J1, ok, J_r, mu, B_r = _system_law(
                L, row_starts, generalized_stack, Ibm, base_map, *self.pinv.qr_guards
            )
            if ok:
                return J1, ReactionlessMap(J_r, mu, m, Ibm.shape[0]), B_r
        else:
            J1 = _block_products(L, row_starts, generalized_stack)
        law = self.map(J1, Ibm)
        return J1, law, base_map @ law.J_r

    def solve(
        self, J1: np.ndarray, coupling_inertia: np.ndarray, s_dot: np.ndarray
    ) -> ReactionlessSolution:
        """Joint rates [rad/s] realising feature rates ``s_dot`` with zero base rotation (eq. 6).

        ``J1`` (m, n), ``coupling_inertia`` = ``I~_bm`` (3, n) [kg m^2], ``s_dot`` (m,).
        Raises :class:`NumericalError` on non-finite input; never returns NaN.
        """
        if not np.all(np.isfinite(s_dot)):
            raise NumericalError("feature velocity has non-finite entries")
        mp = self.map(J1, coupling_inertia)
        return ReactionlessSolution(mp.J_r @ s_dot, mp)

    def singularity_index(self, J1: np.ndarray, coupling_inertia: np.ndarray) -> float:
        """``mu = sqrt(det(J_s J_s^T))`` (eq. 9) [(kg m^2)^3] at one configuration (the ``mu``
        of :meth:`map`, its one implementation)."""
        return self.map(J1, coupling_inertia).mu
