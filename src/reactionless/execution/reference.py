"""The planned motion between samples as a joint reference, and the free-floating inverse
dynamics that turns it into joint torques.

Joint reference (:class:`HermiteReference`): on each interval ``[t_{i-1}, t_i]`` the cubic
Hermite through ``theta_{i-1} = joint_positions[i-1]`` and ``theta_i = joint_positions[i]``
with a start rate and an end rate (``robot.hermite.hermite_state``, the plan file's one Hermite):

* version-2 cubic-Hermite plans (:meth:`HermiteReference.from_plan`): the plan's own
  representation, the start rate ``joint_velocities[i]`` and the end rate
  ``joint_velocities_end[i]`` (both the reactionless law at the interval's ends): exactly the
  motion ``verify`` re-simulates. The rate may jump at a sample (the feature rate held by the
  next extension differs); the controller's PD absorbs the jump.
* held-rate plans (version 1, Euler): a C^1 curve through the samples with the rates
  ``r_0 = 0``, ``r_i = joint_velocities[i + 1]`` for ``0 < i < N - 1`` (the law's rate
  computed at node ``i``), ``r_{N-1} = 0`` (:meth:`HermiteReference.from_samples`).

After the last sample the reference holds the last position at rest.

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

from reactionless.planfile import PlanFile
from reactionless.robot import FreeFloatingRobot
from reactionless.robot.hermite import hermite_state

__all__ = ["HermiteReference", "FreeFloatingInverseDynamics", "sample_rates"]


def sample_rates(joint_velocities: np.ndarray) -> np.ndarray:
    """(N, n) rates at the samples [rad/s] from a held-rate plan's ``joint_velocities`` (see the
    module docstring): zero at both ends, else the rate held over the following interval."""
    jv = np.asarray(joint_velocities, dtype=float)
    r = np.zeros_like(jv)
    r[1:-1] = jv[2:]
    return r


@dataclass(frozen=True)
class HermiteReference:
    """Piecewise cubic Hermite joint trajectory: row ``i >= 1`` of ``start_rates`` and
    ``end_rates`` (N, n) [rad/s] are the rates at both ends of ``[time[i-1], time[i]]``."""

    time: np.ndarray
    positions: np.ndarray
    start_rates: np.ndarray
    end_rates: np.ndarray

    @classmethod
    def from_plan(cls, plan: PlanFile) -> HermiteReference:
        """The plan's own motion between samples (module docstring): its cubic Hermite for a
        version-2 plan, the C^1 curve of :meth:`from_samples` for a held-rate plan."""
        a = plan.arrays
        if plan.interpolation == "cubic_hermite":
            return cls(
                np.asarray(a["time"], float),
                np.asarray(a["joint_positions"], float),
                np.asarray(a["joint_velocities"], float),
                np.asarray(plan.joint_velocities_end(), float),
            )
        return cls.from_samples(a["time"], a["joint_positions"], a["joint_velocities"])

    @classmethod
    def from_samples(cls, time: np.ndarray, joint_positions: np.ndarray, joint_velocities):
        """The C^1 curve through a held-rate plan's samples (rates :func:`sample_rates`)."""
        r = sample_rates(joint_velocities)
        start = np.vstack([r[:1], r[:-1]])
        return cls(np.asarray(time, float), np.asarray(joint_positions, float), start, r)

    @property
    def duration(self) -> float:
        return float(self.time[-1] - self.time[0])

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(theta, theta_dot, theta_ddot)`` at time ``t`` [s] ([rad], [rad/s], [rad/s^2]);
        at a sample, the interval that starts there."""
        T = self.time
        if t >= T[-1]:
            z = np.zeros(self.positions.shape[1])
            return self.positions[-1].copy(), z, z.copy()
        t = max(float(t), float(T[0]))
        i = int(np.searchsorted(T, t, side="right"))
        i = min(max(i, 1), len(T) - 1)
        h = T[i] - T[i - 1]
        return hermite_state(
            self.positions[i - 1],
            self.positions[i],
            h * self.start_rates[i],
            h * self.end_rates[i],
            h,
            (t - T[i - 1]) / h,
        )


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
