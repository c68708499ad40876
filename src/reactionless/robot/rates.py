"""Rates of the momentum maps along a motion (issue 10: the analytic slope of the ``mu`` climb).

Along a velocity ``v = [v_b; theta_dot]`` (nv,) (base twist in the base frame, as ``q`` moves
under ``pin.integrate``), the mass matrix changes at ``M_dot = C + C^T`` (Pinocchio's Coriolis
matrix ``C(q, v)``: ``M_dot - 2 C`` is skew-symmetric) and every camera's LOCAL frame Jacobian at
``J_dot`` (``pin.getFrameJacobianTimeVariation``). With ``X = H_b^{-1} H_bm`` (``base_map =
-X``), ``S`` the Schur complement of the linear block of ``H_b`` (``S^{-1} = (H_b^{-1})_ww``)
and ``I~_bm = S X_w`` (:func:`reactionless.robot.model._momentum_maps`):

    X_dot      = H_b^{-1} (H_bm_dot - H_b_dot X)
    S_dot      = S (H_b^{-1} H_b_dot H_b^{-1})_ww S
    I~_bm_dot  = S_dot X_w + S X_w_dot
    J_g_dot    = J_m_dot - J_b_dot X - J_b X_dot                 (J_g = J_m + J_b base_map)

``tests/test_mu_rate.py`` checks both against central finite differences on the manifold.
"""

from __future__ import annotations

import weakref

import numpy as np
import pinocchio as pin

from reactionless.jit import kernel
from reactionless.robot.model import FreeFloatingRobot, RobotState

__all__ = ["momentum_rates"]

#: one Pinocchio ``Data`` per robot for the rates, so that they never touch the ``Data`` the
#: robot's :meth:`~FreeFloatingRobot.evaluate` fills
_DATA: weakref.WeakKeyDictionary[FreeFloatingRobot, pin.Data] = weakref.WeakKeyDictionary()


def momentum_rates(
    robot: FreeFloatingRobot, state: RobotState, v: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``(I~_bm_dot (3, n), G_dot (6k, n))``: the rates of the coupling inertia [kg m^2 / s] and
    of the stacked generalized Jacobians (``RobotState.generalized_stack``) along the velocity
    ``v`` (nv,) at ``state`` (the module docstring), per unit time of ``v``."""
    model = robot.model
    data = _DATA.get(robot)
    if data is None:
        data = _DATA.setdefault(robot, model.createData())
    q = state.q
    C = pin.computeCoriolisMatrix(model, data, q, v)
    pin.computeJointJacobiansTimeVariation(model, data, q, v)
    local = pin.ReferenceFrame.LOCAL
    Jd = np.concatenate(
        [pin.getFrameJacobianTimeVariation(model, data, i, local) for i in robot._camera_ids]
    )
    J = np.concatenate(state.camera_jacobians)
    return _rates(state.mass_matrix, C, state.base_map, state.base_rotational_inertia, J, Jd)


@kernel
def _rates(
    M: np.ndarray, C: np.ndarray, base_map: np.ndarray, S: np.ndarray, J: np.ndarray, Jd: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The formulas of the module docstring (``M``: mass matrix, ``C`` the Coriolis matrix
    (nv, nv), ``M_dot = C + C^T``; ``J``, ``Jd``: stacked LOCAL camera Jacobians and their rates
    (6k, nv))."""
    X = np.ascontiguousarray(-base_map)
    Hb_inv = np.linalg.inv(np.ascontiguousarray(M[:6, :6]))
    Hb_d = np.ascontiguousarray(C[:6, :6] + C[:6, :6].T)
    Hbm_d = np.ascontiguousarray(C[:6, 6:] + C[6:, :6].T)
    Xd = Hb_inv @ (Hbm_d - Hb_d @ X)
    W = np.ascontiguousarray((Hb_inv @ Hb_d @ Hb_inv)[3:, 3:])
    Sd = S @ W @ S
    Ibm_d = Sd @ np.ascontiguousarray(X[3:]) + S @ np.ascontiguousarray(Xd[3:])
    Jb = np.ascontiguousarray(J[:, :6])
    G_d = Jd[:, 6:] - np.ascontiguousarray(Jd[:, :6]) @ X - Jb @ Xd
    return Ibm_d, G_d
