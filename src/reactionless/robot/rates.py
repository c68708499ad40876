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
    (6k, nv)), from one solve with ``H_b``: ``[X_dot | K] = H_b^{-1} [H_bm_dot - H_b_dot X |
    E_w]``, ``K = H_b^{-1} E_w`` the angular columns of ``H_b^{-1}``, so that ``(H_b^{-1}
    H_b_dot H_b^{-1})_ww = K^T H_b_dot K``."""
    n = base_map.shape[1]
    Hb_d = np.empty((6, 6))
    for i in range(6):
        for j in range(6):
            Hb_d[i, j] = C[i, j] + C[j, i]
    rhs = np.zeros((6, n + 3))
    for i in range(6):
        for c in range(n):
            t = C[i, 6 + c] + C[6 + c, i]  # H_bm_dot
            for k in range(6):
                t += Hb_d[i, k] * base_map[k, c]  # - H_b_dot X, X = -base_map
            rhs[i, c] = t
    for i in range(3):
        rhs[3 + i, n + i] = 1.0
    Y = np.linalg.solve(np.ascontiguousarray(M[:6, :6]), rhs)
    W = np.zeros((3, 3))  # K^T H_b_dot K
    for a in range(3):
        for b in range(3):
            t = 0.0
            for i in range(6):
                for j in range(6):
                    t += Y[i, n + a] * Hb_d[i, j] * Y[j, n + b]
            W[a, b] = t
    Sd = S @ W @ S
    Ibm_d = np.zeros((3, n))
    for i in range(3):
        for c in range(n):
            t = 0.0
            for k in range(3):
                t += -Sd[i, k] * base_map[3 + k, c] + S[i, k] * Y[3 + k, c]
            Ibm_d[i, c] = t
    G_d = np.empty((J.shape[0], n))
    for r in range(J.shape[0]):
        for c in range(n):
            t = Jd[r, 6 + c]
            for k in range(6):
                t += Jd[r, k] * base_map[k, c] - J[r, k] * Y[k, c]
            G_d[r, c] = t
    return Ibm_d, G_d
