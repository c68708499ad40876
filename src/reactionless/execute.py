"""Executed motion: what the robot does between the nodes (issue: executed base reaction).

A plan holds each sample's joint rates over its interval (zero-order hold). The base is not
commanded: it follows from momentum conservation, ``v_b(t) = -H_b(q(t))^{-1} H_bm(q(t))
theta_dot``, continuously. The planner makes the base angular velocity zero at the start of each
interval only, so during the interval the base turns a little. :func:`simulate_execution`
integrates the free-floating motion at fine substeps (classical RK4 with stage velocities
composed by ``pin.integrate``; the tests check it converges at fourth order) and reports the
executed attitude drift and final configuration.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from reactionless.robot import FreeFloatingRobot

__all__ = ["Execution", "simulate_execution", "attitude_angle"]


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
) -> Execution:
    """Integrate the free-floating robot under the plan's joint rates.

    ``joint_velocities`` (N, n): row ``i >= 1`` is held over ``(t_{i-1}, t_i]`` [rad/s] (row 0,
    the start, is at rest); ``dt`` [s] the sample interval; ``substeps`` RK4 steps per interval.
    """
    model = robot.model
    N = joint_velocities.shape[0]
    h = dt / substeps
    q = np.array(q0, dtype=float)
    Q = np.empty((N, q.shape[0]))
    Q[0] = q
    c0 = robot.center_of_mass(q)
    com = 0.0

    def f(qq: np.ndarray, td: np.ndarray) -> np.ndarray:
        return np.concatenate([robot.base_map(qq) @ td, td])

    for i in range(1, N):
        td = joint_velocities[i]
        if np.any(td != 0.0):
            for _ in range(substeps):
                k1 = f(q, td)
                k2 = f(pin.integrate(model, q, k1 * (h / 2)), td)
                k3 = f(pin.integrate(model, q, k2 * (h / 2)), td)
                k4 = f(pin.integrate(model, q, k3 * h), td)
                q = pin.integrate(model, q, (k1 + 2 * k2 + 2 * k3 + k4) * (h / 6))
        Q[i] = q
        com = max(com, float(np.linalg.norm(robot.center_of_mass(q) - c0)))
    drift = np.array([attitude_angle(Q[0], qi) for qi in Q])
    return Execution(Q, drift, com, substeps)
