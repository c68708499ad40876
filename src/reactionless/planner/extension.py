"""One extension step shared by the RRT and the direct servo: hold a feature rate for ``dt``,
turn it into reactionless joint rates (eq. 7) and a zero-momentum base twist (eq. 8), integrate
on the manifold, and validate every (sub)step against the constraints."""

from __future__ import annotations

import numpy as np

from reactionless.errors import NumericalError
from reactionless.planner.constraints import Constraints
from reactionless.servo import EyeInHandSystem, SystemState

__all__ = ["integrate_step", "StepRow"]

StepRow = tuple[np.ndarray, np.ndarray, SystemState]


def integrate_step(
    system: EyeInHandSystem,
    constraints: Constraints,
    q_p: np.ndarray,
    J_r: np.ndarray,
    B_r: np.ndarray,
    sdot: np.ndarray,
    dt: float,
    substeps: int = 1,
) -> tuple[list[StepRow], str]:
    """Integrate ``dt`` [s] from ``q_p`` holding the raw feature rate ``sdot``.

    ``J_r`` (n, m) and ``B_r`` (6, m) are the reactionless map at ``q_p``. With ``substeps = n``
    the step is split in ``n`` equal parts and the map is re-evaluated at the start of each part
    (the remedy to the executed base drift). Returns ``([(q_end, v, state_at_q_end), ...], "")``,
    one row per substep, or ``([], cause)`` when a constraint or the numerics fail on the way.
    """
    h = dt / substeps
    q = q_p
    rows: list[StepRow] = []
    for k in range(substeps):
        if k > 0:
            st_k = rows[-1][2]
            J_r, B_r = st_k.law.J_r, st_k.B_r
        v = np.concatenate([B_r @ sdot, J_r @ sdot])
        if not np.all(np.isfinite(v)):
            return [], "numerical"
        q = system.robot.integrate(q, v, h)
        if not np.all(np.isfinite(q)):
            return [], "numerical"
        if not constraints.joints_ok(q[7:]):
            return [], "joint_limit"
        try:
            st = system.evaluate(q)
        except NumericalError:
            return [], "numerical"
        cause = constraints.check(st)
        if cause:
            return [], cause
        rows.append((q, v, st))
    return rows, ""
