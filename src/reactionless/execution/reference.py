"""The planned motion between samples: a C^1 cubic Hermite joint trajectory, and the free-floating
inverse dynamics that turns it into joint torques.

Joint reference. Through the plan's samples ``theta_i = joint_positions[i]`` at ``t_i``, with
rates at the samples

    ``r_0 = 0`` (the start is at rest), ``r_i = joint_velocities[i + 1]`` for ``0 < i < N - 1``
    (the law's rate computed at node ``i``: the rate the plan holds over the interval that
    starts there, so the reference is reactionless at every node), ``r_{N-1} = 0`` (the end at
    rest; the plan's last rate is ~1e-5 rad/s),

each interval is the cubic Hermite polynomial through ``(theta_i, r_i)`` and ``(theta_{i+1},
r_{i+1})``: positions and rates continuous (C^1), accelerations piecewise linear. After the last
sample the reference holds the last position.

Inverse dynamics of the free-floating system. With ``M`` (nv x nv) the mass matrix and ``h`` the
Coriolis/centrifugal forces (``pin.nonLinearEffects`` without gravity) at the measured state, the
equations of motion are ``M [a_b; a] + h = [0; tau]``: no wrench on the base. For a commanded
joint acceleration ``a`` the base rows give the base acceleration ``a_b = -M_bb^{-1} (M_bm a +
h_b)`` and the joint rows the torque ``tau = M_mb a_b + M_mm a + h_m``. The tracking controller
commands ``a = a_ref + Kp (theta_ref - theta) + Kd (theta_dot_ref - theta_dot)``: the feed-forward
of the planned acceleration plus PD on the joint error, both through the free-floating joint-space
inertia (the Schur complement ``M_mm - M_mb M_bb^{-1} M_bm``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from reactionless.robot import FreeFloatingRobot

__all__ = ["HermiteReference", "FreeFloatingInverseDynamics", "sample_rates"]


def sample_rates(joint_velocities: np.ndarray) -> np.ndarray:
    """(N, n) rates at the samples [rad/s] from a plan's ``joint_velocities`` (see the module
    docstring): zero at both ends, else the rate held over the following interval."""
    jv = np.asarray(joint_velocities, dtype=float)
    r = np.zeros_like(jv)
    r[1:-1] = jv[2:]
    return r


@dataclass(frozen=True)
class HermiteReference:
    """C^1 cubic Hermite joint trajectory through samples ``(time, positions, rates)``."""

    time: np.ndarray
    positions: np.ndarray
    rates: np.ndarray

    @classmethod
    def from_plan(cls, time: np.ndarray, joint_positions: np.ndarray, joint_velocities):
        return cls(
            np.asarray(time, float),
            np.asarray(joint_positions, float),
            sample_rates(joint_velocities),
        )

    @property
    def duration(self) -> float:
        return float(self.time[-1] - self.time[0])

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(theta, theta_dot, theta_ddot)`` at time ``t`` [s] ([rad], [rad/s], [rad/s^2])."""
        T = self.time
        if t >= T[-1]:
            z = np.zeros(self.positions.shape[1])
            return self.positions[-1].copy(), z, z.copy()
        t = max(float(t), float(T[0]))
        i = int(np.searchsorted(T, t, side="right")) - 1
        i = min(max(i, 0), len(T) - 2)
        h = T[i + 1] - T[i]
        s = (t - T[i]) / h
        p0, p1 = self.positions[i], self.positions[i + 1]
        m0, m1 = self.rates[i] * h, self.rates[i + 1] * h
        s2, s3 = s * s, s * s * s
        pos = (
            (2 * s3 - 3 * s2 + 1) * p0
            + (s3 - 2 * s2 + s) * m0
            + (-2 * s3 + 3 * s2) * p1
            + (s3 - s2) * m1
        )
        vel = (
            (6 * s2 - 6 * s) * p0
            + (3 * s2 - 4 * s + 1) * m0
            + (-6 * s2 + 6 * s) * p1
            + (3 * s2 - 2 * s) * m1
        ) / h
        acc = ((12 * s - 6) * p0 + (6 * s - 4) * m0 + (-12 * s + 6) * p1 + (6 * s - 2) * m1) / (
            h * h
        )
        return pos, vel, acc


class FreeFloatingInverseDynamics:
    """Joint torques [N m] for commanded joint accelerations with no base wrench (module docstring).

    The mass matrix is the robot's (``FreeFloatingRobot``, one implementation); the Coriolis and
    centrifugal forces come from a copy of its Pinocchio model with gravity zero."""

    def __init__(self, robot: FreeFloatingRobot):
        self.robot = robot
        self.model = pin.Model(robot.model)
        self.model.gravity = pin.Motion.Zero()
        self.data = self.model.createData()

    def torque(self, q: np.ndarray, v: np.ndarray, a_joint: np.ndarray) -> np.ndarray:
        """``tau`` (n,) realising joint accelerations ``a_joint`` [rad/s^2] at state ``(q, v)``
        (Pinocchio convention) with zero wrench on the base."""
        M = self.robot._mass_matrix(q)
        h = pin.nonLinearEffects(self.model, self.data, q, v)
        a_b = -np.linalg.solve(M[:6, :6], M[:6, 6:] @ a_joint + h[:6])
        return M[6:, :6] @ a_b + M[6:, 6:] @ a_joint + h[6:]
