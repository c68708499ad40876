"""One extension step shared by the RRT and the direct servo: hold a feature rate for ``dt``,
turn it into reactionless joint rates (eq. 7) and a zero-momentum base twist (eq. 8), integrate
on the manifold, and validate every (sub)step against the constraints.

Results are typed: :class:`Step` (the integrated substeps, or the violated constraint) from
:func:`integrate_step`, and :class:`Extension` (the new tree node, or why there is none) from the
planner's extension of a node.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from reactionless.errors import NumericalError
from reactionless.planner.constraints import Constraints
from reactionless.servo import EyeInHandSystem, SystemState, reactionless_velocity

__all__ = ["Extension", "Step", "Substep", "integrate_step"]


@dataclass(frozen=True, eq=False)
class Substep:
    """One integrated part of a step.

    Attributes:
        q: configuration reached at the end of the substep (nq,).
        v: velocity ``[v_b; theta_dot]`` (nv,) held during the substep (base frame twist).
        state: the system evaluated at ``q`` (valid under every constraint).
    """

    q: np.ndarray
    v: np.ndarray
    state: SystemState


@dataclass(frozen=True, eq=False)
class Step:
    """What :func:`integrate_step` returns: every substep when ``ok``, else the ``cause`` (one of
    :data:`~reactionless.planner.constraints.CAUSES`) and no rows."""

    rows: tuple[Substep, ...] = ()
    cause: str = ""

    @property
    def ok(self) -> bool:
        return not self.cause

    @property
    def end(self) -> Substep:
        """The last substep (the configuration at the end of the whole step)."""
        return self.rows[-1]


@dataclass(frozen=True)
class Extension:
    """Outcome of extending a tree node: the new node's index when ``ok``, else ``node == -1``
    and the rejection ``cause`` (a key of the planner's rejection counters)."""

    node: int = -1
    cause: str = ""

    @property
    def ok(self) -> bool:
        return self.node >= 0


def integrate_step(
    system: EyeInHandSystem,
    constraints: Constraints,
    q_p: np.ndarray,
    J_r: np.ndarray,
    B_r: np.ndarray,
    sdot: np.ndarray,
    dt: float,
    substeps: int = 1,
    reference: np.ndarray | None = None,
    extra: np.ndarray | None = None,
    extra_at: Callable[[SystemState], np.ndarray | None] | None = None,
) -> Step:
    """Integrate ``dt`` [s] from ``q_p`` holding the raw feature rate ``sdot``.

    ``J_r`` (n, m) and ``B_r`` (6, m) are the reactionless map at ``q_p``. With ``substeps = n``
    the step is split in ``n`` equal parts and the map is re-evaluated at the start of each part
    (the remedy to the executed base drift). Returns a :class:`Step` with one row per substep,
    or with the ``cause`` when a constraint or the numerics fail on the way.
    ``reference``: the raw features at ``q_p``, against which orientation features are unwrapped
    (each substep against the previous one), so that they stay continuous along the motion.
    ``extra`` (nv,) is a velocity added to the first part (the planner's self-motion,
    ``planner/steering.py``) and ``extra_at(state)`` the one added to each later part,
    evaluated at its start.
    """
    h = dt / substeps
    q = q_p
    rows: list[Substep] = []
    for k in range(substeps):
        if k > 0:
            st_k = rows[-1].state
            J_r, B_r = st_k.law.J_r, st_k.B_r
            reference = st_k.features
        v = reactionless_velocity(J_r, B_r, sdot)
        add = extra if k == 0 else (extra_at(rows[-1].state) if extra_at is not None else None)
        if add is not None:
            v = v + add
        if not np.all(np.isfinite(v)):
            return Step(cause="numerical")
        q = system.robot.integrate(q, v, h)
        if not np.all(np.isfinite(q)):
            return Step(cause="numerical")
        if not constraints.joints_ok(q[7:]):
            return Step(cause="joint_limit")
        try:
            st = system.evaluate(q, reference)
        except NumericalError:
            return Step(cause="numerical")
        cause = constraints.check(st)
        if cause:
            return Step(cause=cause)
        rows.append(Substep(q, v, st))
    return Step(tuple(rows))
