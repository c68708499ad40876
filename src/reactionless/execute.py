"""Executed motion: what the robot does between the nodes (issue: executed base reaction).

Two joint motions between the samples (docs/plan-file.md):

* held rates (Euler plans, every version-1 file): each sample's joint rates are held over its
  interval, the joint angles are linear in time. The planner makes the base angular velocity
  zero at the start of each interval only, so during the interval the base turns a little.
* cubic Hermite (version-2 RK4 plans): on ``[t_{i-1}, t_i]`` the joint angles are the cubic
  Hermite through ``theta_{i-1}``, ``theta_i`` with the rates ``joint_velocities[i]`` at the
  start and ``joint_velocities_end[i]`` at the end (:mod:`reactionless.robot.hermite`, the one
  implementation, re-exported here as ``hermite_point`` and ``hermite_state``), fourth-order
  consistent with the planner's RK4 nodes.

The base is not commanded: it follows from momentum conservation, ``v_b(t) = -H_b(q(t))^{-1}
H_bm(q(t)) theta_dot``, continuously. :func:`simulate_execution` integrates the free-floating
motion and reports the executed attitude drift and final configuration.

Integrator: the base-frame twist ``v_b(t) = base_map(theta(t)) theta_dot`` depends on the joint
angles only (the mass matrix of a free-flyer in base coordinates does not depend on the base
pose). The base pose ``g`` obeys ``g' = g v_b(t)^`` on SE(3), integrated with the fourth-order
commutator-free Magnus method: ``g <- g exp(h (a A1 + b A2)) exp(h (b A1 + a A2))`` with
``A1, A2`` the twists at the two Gauss points of each substep, ``a, b = 1/4 +- sqrt(3)/6``.
The tests check fourth-order convergence and that the centre of mass stays put.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from reactionless.robot import FreeFloatingRobot
from reactionless.robot.hermite import hermite_point, hermite_state

__all__ = ["Execution", "simulate_execution", "attitude_angle", "hermite_point", "hermite_state"]


@dataclass(frozen=True, eq=False)
class Execution:
    """Result of re-simulating a plan.

    Attributes:
        q: (N, nq) executed configuration at each sample time.
        attitude_drift: (N,) rotation angle of the base from the start [rad].
        com_drift: largest displacement of the centre of mass [m] (zero linear momentum keeps it).
        substeps: integration substeps per interval.
    """

    q: np.ndarray
    attitude_drift: np.ndarray
    com_drift: float
    substeps: int

    @property
    def max_attitude_drift(self) -> float:
        return float(self.attitude_drift.max())


def attitude_angle(q0: np.ndarray, q1: np.ndarray) -> float:
    """Angle [rad] of the rotation from the base attitude of ``q0`` to that of ``q1``."""
    R0 = pin.Quaternion(q0[3:7]).toRotationMatrix()
    R1 = pin.Quaternion(q1[3:7]).toRotationMatrix()
    return float(np.linalg.norm(pin.log3(R0.T @ R1)))


def simulate_execution(
    robot: FreeFloatingRobot,
    q0: np.ndarray,
    joint_velocities: np.ndarray,
    dt: float,
    substeps: int = 8,
    joint_positions: np.ndarray | None = None,
    joint_velocities_end: np.ndarray | None = None,
) -> Execution:
    """Integrate the free-floating robot under the plan's joint motion.

    ``joint_velocities`` (N, n): row ``i >= 1`` is the rate at the start of ``(t_{i-1}, t_i]``
    [rad/s] (row 0, the start, is at rest); ``dt`` [s] the sample interval; ``substeps`` Magnus
    steps per interval. Without ``joint_velocities_end`` the rates are held (joint angles linear
    in time from ``q0``); with it (N, n), the rates at the end of each interval, and the sample
    joint angles ``joint_positions`` (N, n), the joint angles are the cubic Hermite of the
    module docstring.
    """
    hermite = joint_velocities_end is not None
    if hermite and joint_positions is None:
        raise ValueError("a cubic-Hermite execution needs the sample joint angles")
    N = joint_velocities.shape[0]
    h = dt / substeps
    q = np.array(q0, dtype=float)
    Q = np.empty((N, q.shape[0]))
    Q[0] = q
    c0 = robot.center_of_mass(q)
    com = 0.0
    g = pin.XYZQUATToSE3(q[:7])
    theta = q[7:].copy()
    c1, c2 = 0.5 - np.sqrt(3) / 6, 0.5 + np.sqrt(3) / 6
    a, b = 0.25 + np.sqrt(3) / 6, 0.25 - np.sqrt(3) / 6
    q_joint = np.zeros_like(q)
    q_joint[6] = 1.0  # identity base: base_map depends on the joint angles only

    def twist(th: np.ndarray, td: np.ndarray) -> np.ndarray:
        q_joint[7:] = th
        return robot.base_map(q_joint) @ td

    for i in range(1, N):
        td = joint_velocities[i]
        if hermite:
            assert joint_positions is not None and joint_velocities_end is not None
            th0, th1 = joint_positions[i - 1], joint_positions[i]
            m0, m1 = dt * td, dt * joint_velocities_end[i]
            if np.any(m0 != 0.0) or np.any(m1 != 0.0):
                for k in range(substeps):
                    A1 = twist(*hermite_point(th0, th1, m0, m1, dt, (k + c1) / substeps))
                    A2 = twist(*hermite_point(th0, th1, m0, m1, dt, (k + c2) / substeps))
                    g = _magnus(g, h, a, b, A1, A2)
            theta = np.array(th1, dtype=float)
        elif np.any(td != 0.0):
            for k in range(substeps):
                th0 = theta + (k * h) * td
                A1 = twist(th0 + (c1 * h) * td, td)
                A2 = twist(th0 + (c2 * h) * td, td)
                g = _magnus(g, h, a, b, A1, A2)
            theta = theta + dt * td
        q = np.concatenate([pin.SE3ToXYZQUAT(g), theta])
        Q[i] = q
        com = max(com, float(np.linalg.norm(robot.center_of_mass(q) - c0)))
    drift = np.array([attitude_angle(Q[0], qi) for qi in Q])
    return Execution(Q, drift, com, substeps)


def _magnus(g: pin.SE3, h: float, a: float, b: float, A1: np.ndarray, A2: np.ndarray) -> pin.SE3:
    """One fourth-order commutator-free Magnus step of ``g' = g v_b^`` (twists at Gauss points)."""
    return (
        g
        * pin.exp6(pin.Motion(h * (a * A1 + b * A2)))
        * pin.exp6(pin.Motion(h * (b * A1 + a * A2)))
    )
