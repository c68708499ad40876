"""The plan file's cubic Hermite joint motion between two samples, and the base rotation it
executes (docs/plan-file.md, "Continuous representation").

On ``[t_{i-1}, t_i]`` (length ``dt``) the joint angles are the cubic Hermite through
``theta_{i-1}``, ``theta_i`` with the rates ``r0`` at the start and ``r1`` at the end,
``tau = (t - t_{i-1}) / dt``, ``m0 = dt r0``, ``m1 = dt r1``::

    theta(t) = h00 theta_{i-1} + h10 m0 + h01 theta_i + h11 m1
    h00 = 2 tau^3 - 3 tau^2 + 1, h10 = tau^3 - 2 tau^2 + tau,
    h01 = -2 tau^3 + 3 tau^2,    h11 = tau^3 - tau^2

:func:`hermite_point` (angles and rates) is the one implementation, :func:`hermite_state` adds the
acceleration (verify's re-simulation, the executed reference, the clearance bound and the
planner's drift estimate all call them).

:func:`interval_base_rotation` estimates the base rotation an interval executes under that
motion, the base following momentum conservation: the base angular velocity (base frame)
``w(t) = [base_map(theta(t)) theta_dot(t)]_w`` is zero at both ends of an interval of a
reactionless plan (the law holds at the samples), so the rotation vector over the interval is
``int w dt`` to second order in the rotation (the base turns by ~1e-8 rad, the neglected
commutator terms are ~1e-16), and the four-point Gauss-Lobatto rule (exact for quintics) needs
only its two interior nodes::

    d_i = dt * 5/12 * (w(tau_-) + w(tau_+)),    tau_+- = (1 +- 1/sqrt(5)) / 2

(two momentum maps per interval, no law evaluation). Measured on a 245-interval near-singularity
plan against the Magnus re-simulation of verify: median relative error 2e-5 per interval (the
one-point Simpson rule ``(2 dt / 3) w(1/2)``: 36 %).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from reactionless.robot.model import FreeFloatingRobot

__all__ = [
    "LOBATTO_NODES",
    "hermite_point",
    "hermite_state",
    "interval_base_rotation",
    "interval_base_rotations",
]

#: The interior nodes of the four-point Gauss-Lobatto rule on [0, 1] (weights 5/12 each; the end
#: nodes, weight 1/12, carry no base rotation in a reactionless plan).
LOBATTO_NODES = ((1.0 - 1.0 / math.sqrt(5.0)) / 2.0, (1.0 + 1.0 / math.sqrt(5.0)) / 2.0)


def hermite_point(
    th0: np.ndarray, th1: np.ndarray, m0: np.ndarray, m1: np.ndarray, dt: float, tau: float
) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles [rad] and rates [rad/s] of the cubic Hermite at ``tau`` in [0, 1] of an
    interval of ``dt`` [s]: ends ``th0``, ``th1``, end rates times ``dt`` ``m0``, ``m1``
    (elementwise: rows of stacked intervals work too)."""
    t2, t3 = tau * tau, tau * tau * tau
    theta = (2 * t3 - 3 * t2 + 1) * th0 + (t3 - 2 * t2 + tau) * m0 + (3 * t2 - 2 * t3) * th1
    theta = theta + (t3 - t2) * m1
    rate = ((6 * t2 - 6 * tau) * (th0 - th1) + (3 * t2 - 4 * tau + 1) * m0) / dt
    rate = rate + ((3 * t2 - 2 * tau) * m1) / dt
    return theta, rate


def hermite_state(
    th0: np.ndarray, th1: np.ndarray, m0: np.ndarray, m1: np.ndarray, dt: float, tau: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`hermite_point` and the acceleration [rad/s^2]: the one cubic Hermite of the plan
    file (module docstring), for verify's re-simulation and the executed reference alike."""
    theta, rate = hermite_point(th0, th1, m0, m1, dt, tau)
    acc = ((12 * tau - 6) * (th0 - th1) + (6 * tau - 4) * m0 + (6 * tau - 2) * m1) / (dt * dt)
    return theta, rate, acc


def interval_base_rotation(
    robot: FreeFloatingRobot,
    th0: np.ndarray,
    th1: np.ndarray,
    r0: np.ndarray,
    r1: np.ndarray,
    dt: float,
) -> np.ndarray:
    """(3,) estimated base rotation vector [rad] (base frame) executed over one interval of
    ``dt`` [s] of the cubic-Hermite joint motion from ``th0`` to ``th1`` [rad] with the rates
    ``r0`` at its start and ``r1`` at its end [rad/s] (module docstring: the two interior
    Gauss-Lobatto nodes, one zero-momentum base map each). The one implementation: the planner's
    per-substep check (``max_edge_rotation``) and :func:`interval_base_rotations` call it."""
    m0, m1 = dt * r0, dt * r1
    q = np.zeros(robot.nq)
    q[6] = 1.0  # identity base: the base map depends on the joint angles only
    w = np.zeros(3)
    for tau in LOBATTO_NODES:
        th, td = hermite_point(th0, th1, m0, m1, dt, tau)
        q[7:] = th
        w += (robot.base_map(q) @ td)[3:]
    return (dt * 5.0 / 12.0) * w


def interval_base_rotations(
    robot: FreeFloatingRobot,
    theta: np.ndarray,
    rates: np.ndarray,
    rates_end: np.ndarray,
    dt: float,
) -> np.ndarray:
    """(N, 3) estimated base rotation vector [rad] (base frame) executed over each interval of a
    cubic-Hermite joint motion (:func:`interval_base_rotation` per interval); row 0 (the start)
    is zero, and so is every interval whose end rates are both zero (at rest: not evaluated).

    ``robot``: the free-floating model; ``theta`` (N, n) the sample
    joint angles [rad]; ``rates`` (N, n) the joint rates at the start of each interval ending at
    row ``i`` and ``rates_end`` (N, n) at its end [rad/s]; ``dt`` the sample interval [s]. The
    path's executed attitude drift is then about ``max_k |sum_{i <= k} d_i|`` (the base turns
    so little that the rotation vectors add)."""
    N = theta.shape[0]
    out = np.zeros((N, 3))
    m0, m1 = dt * rates[1:], dt * rates_end[1:]
    moving = np.flatnonzero(np.any(m0 != 0.0, axis=1) | np.any(m1 != 0.0, axis=1))
    for i in moving:
        out[i + 1] = interval_base_rotation(
            robot, theta[i], theta[i + 1], rates[i + 1], rates_end[i + 1], dt
        )
    return out
