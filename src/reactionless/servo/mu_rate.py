"""The self-motion of the reactionless law and the slope of the singularity index along it
(issue 10: the ``mu`` climb of the planner without a second ``system.evaluate``).

With ``A = [J1; I~_bm]`` ((m + 3) x n, full row rank) the singularity index of eq. 9 is
``mu^2 = det(A A^T) / det(J1 J1^T)`` (the Schur complement of ``J1 J1^T`` in ``A A^T`` is
``J_s J_s^T``, ``J_s = I~_bm P``), and ``d log det(B B^T) = 2 tr(B^+ dB)`` for a full-row-rank
``B``, so along a motion

    d log mu = tr(A^+ A_dot) - tr(J1^+ J1_dot),    J1_dot = L_dot J_g + L J_g_dot    (eq. 4)

``A^+`` and ``J1^+`` come from the law's QR kernel (``kernels._qr_pinv``, no conditioning guard:
the slope is wanted wherever the law is defined), ``I~_bm_dot`` and ``J_g_dot`` analytically from
Pinocchio (:func:`reactionless.robot.rates.momentum_rates`) and ``L_dot`` from one forward
difference of the interaction rows over :data:`VISION_EPS` of the cameras' own motion (vision
only: no robot evaluation, no law). The self-motion itself is the null space of ``A``: ``A^+``
gives its projector ``P = I - A^+ A``, whose largest column, normalised and refined once, is the
direction (its sign is arbitrary; a climb built on it must be sign-invariant).
``tests/test_mu_rate.py`` checks the slope against a central finite difference of ``mu``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from reactionless.robot.rates import momentum_rates
from reactionless.servo.kernels import _log_mu_slope, _moved_placements, _self_motion
from reactionless.servo.system import EyeInHandSystem, SystemState

__all__ = ["SelfMotion", "self_motion_slope", "VISION_EPS"]

#: Forward-difference step of the interaction rows along the self-motion [rad of the unit joint
#: direction]: truncation ~1e-7 relative, rounding ~1e-9 (the rows are smooth in the pose).
VISION_EPS = 1e-7


class SelfMotion(NamedTuple):
    """The self-motion at one configuration: ``theta_dot`` (n,) the unit joint direction,
    ``v`` (nv,) its momentum-conserving velocity ``[base_map theta_dot; theta_dot]``, and
    ``log_slope`` = ``d log mu / ds`` [1/rad] along it."""

    theta_dot: np.ndarray
    v: np.ndarray
    log_slope: float


def self_motion_slope(system: EyeInHandSystem, state: SystemState) -> SelfMotion | None:
    """The self-motion of ``state`` (the null space of ``[J1; I~_bm]``) and the slope of
    ``log mu`` along it (the module docstring). ``None`` when ``[J1; I~_bm]`` has no null
    space, has a zero row or lost rank, or a number is not finite."""
    rs = state.robot
    ok, t, Ap, J1p = _self_motion(state.J1, rs.coupling_inertia)
    if not ok:
        return None
    v = rs.velocity(t)
    Ibm_d, G_d = momentum_rates(system.robot, rs, v)
    G = rs.generalized_stack
    moved = _moved_placements(rs.camera_placements, G, t, VISION_EPS)
    moved.setflags(write=False)  # as RobotState.camera_placements: the same compiled kernel
    L0 = np.concatenate([o.L for o in state.observations])
    L_d = (system.interaction_rows(moved) - L0) / VISION_EPS
    slope = _log_mu_slope(Ap, J1p, L0, L_d, system.row_starts, G, G_d, Ibm_d)
    if not math.isfinite(slope):
        return None
    return SelfMotion(t, v, slope)
