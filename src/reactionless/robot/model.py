"""Free-floating multibody model: a URDF on a Pinocchio free-flyer root (DESIGN section 2).

Conventions (Pinocchio's, used everywhere inside the library):

- configuration ``q`` (``nq = 7 + n``): base position [m] in the world frame, base orientation
  quaternion ``[x, y, z, w]`` (world from base), then the ``n`` joint positions: angles [rad]
  of revolute and continuous joints (continuous ones unwrapped: :mod:`reactionless.robot.urdf`),
  offsets [m] of prismatic joints;
- velocity ``v`` (``nv = 6 + n``): base twist ``[v; w]`` (linear velocity of the base origin
  [m/s], angular velocity [rad/s]) **expressed in the base frame**, then joint rates [rad/s]
  ([m/s] for prismatic joints);
- a camera twist is the LOCAL frame velocity ``[v; w]`` of the camera frame, in the camera frame.

Everything starts at rest with zero momentum and no external force, so the momentum stays zero:
``H_b v_b + H_bm theta_dot = 0`` with ``H_b`` (6x6) and ``H_bm`` (6xn) the base rows of the
joint-space mass matrix ``M(q)``. The base twist follows as ``v_b = -H_b^{-1} H_bm theta_dot``
(the paper's eq. 8 in momentum form).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin

from reactionless.errors import (
    ConfigurationError,
    FrameNotFound,
    ModelError,
    NumericalError,
    native_reason,
    native_stderr,
    one_line,
)
from reactionless.jit import kernel
from reactionless.robot.urdf import UNBOUNDED, as_revolute

__all__ = ["FreeFloatingRobot", "RobotState", "BUILTIN_VARIANTS", "DUAL_ARM_CAMERAS"]

#: Built-in robots: the paper's Table I model (inertias with z along the link), a physically
#: consistent variant, and Table I's other reading (x along the link, DH style; docs/model.md).
BUILTIN_VARIANTS = ("table1", "physical", "table1-dh")
#: Camera frames (URDF links) of the built-in dual-arm robot, arm 1 first.
DUAL_ARM_CAMERAS = ("arm1_camera", "arm2_camera")
#: Home joint angles of one built-in arm [rad]: pitch joints 2, 4, 6 bent by 30 degrees towards +x,
#: so that each camera looks along world +x (see docs/model.md).
DUAL_ARM_HOME_ARM = (0.0, np.pi / 6, 0.0, np.pi / 6, 0.0, np.pi / 6, 0.0)


@dataclass(frozen=True, eq=False)
class RobotState:
    """Everything the planner needs of one configuration, computed once by
    :meth:`FreeFloatingRobot.evaluate`. Arrays are read-only.

    Attributes:
        q: configuration (nq,) in Pinocchio's free-flyer form.
        mass_matrix: joint-space mass matrix ``M(q)`` (nv, nv) [kg, kg m, kg m^2].
        base_map: ``-H_b^{-1} H_bm`` (6, n): base twist in the base frame per unit joint rate.
        coupling_inertia: ``I~_bm`` (3, n) [kg m^2], base-frame rows; ``I~_bm theta_dot`` is the
            angular momentum left after eliminating the linear momentum (Schur complement), zero
            exactly when the base angular velocity is zero.
        base_rotational_inertia: the matching Schur complement of ``H_b`` (3, 3) [kg m^2]:
            ``w_base = -base_rotational_inertia^{-1} I~_bm theta_dot`` (base frame).
        camera_placements: (k, 4, 4) world-from-camera homogeneous transforms, one per camera
            (``camera_poses`` as ``pin.SE3``).
        camera_jacobians: LOCAL frame Jacobians (6, nv) of each camera (twist in camera frame).
        generalized_jacobians: ``J_g,k`` (6, n): camera twist in the camera frame per unit joint
            rate along the momentum-conserving motion (Umetani-Yoshida generalized Jacobian).
        generalized_stack: (6k, n) every camera's ``J_g,k`` stacked, camera order (the
            ``generalized_jacobians`` are its row blocks).
    """

    q: np.ndarray
    mass_matrix: np.ndarray
    base_map: np.ndarray
    coupling_inertia: np.ndarray
    base_rotational_inertia: np.ndarray
    camera_placements: np.ndarray
    camera_jacobians: tuple[np.ndarray, ...]
    generalized_jacobians: tuple[np.ndarray, ...]
    generalized_stack: np.ndarray

    @cached_property
    def camera_poses(self) -> tuple[pin.SE3, ...]:
        """World-from-camera placements, one per camera."""
        return tuple(pin.SE3(H) for H in self.camera_placements)

    @property
    def base_inertia(self) -> np.ndarray:
        """``H_b`` (6, 6): base block of the mass matrix."""
        return self.mass_matrix[:6, :6]

    @property
    def coupling_block(self) -> np.ndarray:
        """``H_bm`` (6, n): coupling block of the mass matrix."""
        return self.mass_matrix[:6, 6:]

    def base_twist(self, theta_dot: np.ndarray) -> np.ndarray:
        """Base twist ``[v; w]`` [m/s, rad/s] in the base frame that keeps the momentum zero."""
        return self.base_map @ theta_dot

    def velocity(self, theta_dot: np.ndarray) -> np.ndarray:
        """Full momentum-consistent velocity ``v = [v_b; theta_dot]`` (nv,)."""
        return np.concatenate([self.base_map @ theta_dot, theta_dot])

    def base_angular_velocity(self, theta_dot: np.ndarray) -> np.ndarray:
        """Base angular velocity [rad/s] in the base frame under zero momentum."""
        return self.base_map[3:] @ theta_dot

    @property
    def base_rotation(self) -> np.ndarray:
        """World-from-base rotation matrix (3, 3)."""
        return pin.Quaternion(self.q[3:7]).toRotationMatrix()


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


class FreeFloatingRobot:
    """A URDF robot whose root link floats freely (Pinocchio free-flyer root joint).

    Build it with :meth:`builtin` (the paper's dual-arm robot) or :meth:`from_urdf`. Evaluate a
    configuration once with :meth:`evaluate` and read every derived quantity from the returned
    :class:`RobotState`.
    """

    def __init__(self, urdf_text: str, camera_frames: Sequence[str], name: str | None = None):
        # continuous joints: unbounded revolute ones, so q holds unwrapped angles (robot.urdf)
        text, continuous = as_revolute(urdf_text)
        try:
            with native_stderr() as native:  # the C++ parser prints its errors on fd 2
                model = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
        except (RuntimeError, ValueError) as exc:
            first = native_reason(native) or one_line(exc)
            raise ModelError(f"cannot parse URDF: {first}") from exc
        if model.nq != model.nv + 1:
            raise ModelError(
                "only revolute, continuous and prismatic joints are supported below the root"
            )
        _unbound(model, continuous)
        #: names of the URDF's continuous joints (unbounded angles [rad], never wrapped)
        self.continuous_joints: tuple[str, ...] = continuous
        self.urdf = urdf_text
        self.name = name or model.name
        self.model = model
        self._data = model.createData()
        self.joint_names: tuple[str, ...] = tuple(model.names[2:])
        self.n_joints = model.nv - 6
        if self.n_joints < 1:
            raise ModelError("the URDF has no movable joint")
        frames = self._link_names(model)
        ids = []
        for cam in camera_frames:
            if not model.existFrame(cam):
                raise FrameNotFound(cam, frames)
            ids.append(model.getFrameId(cam))
        self.camera_frames: tuple[str, ...] = tuple(camera_frames)
        self._camera_ids = tuple(ids)
        self.lower = _readonly(model.lowerPositionLimit[7:])
        self.upper = _readonly(model.upperPositionLimit[7:])
        #: per-joint rate limits [rad/s] from the URDF's ``<limit velocity>``
        self.velocity_limit = _readonly(model.velocityLimit[6:])
        self.total_mass = float(pin.computeTotalMass(model))
        M0 = pin.crba(model, self._data, pin.neutral(model))
        # Pinocchio 3+ fills the whole matrix; older bindings only the upper triangle
        self._crba_full = bool(np.array_equal(M0, M0.T) and np.any(np.tril(M0, -1)))

    # -- construction -------------------------------------------------------------------------
    @classmethod
    def builtin(cls, variant: str = "table1") -> FreeFloatingRobot:
        """The paper's 14-DoF dual-arm robot: ``"table1"`` (Table I as printed),
        ``"physical"`` (nearest valid inertias and a camera mass on link 7) or ``"table1-dh"``
        (Table I's inertias read with x along the link)."""
        if variant not in BUILTIN_VARIANTS:
            raise ModelError(f"unknown robot variant {variant!r}; choose one of {BUILTIN_VARIANTS}")
        text = builtin_urdf(variant)
        return cls(text, DUAL_ARM_CAMERAS, name=f"dual_arm_{variant}")

    @classmethod
    def from_urdf(cls, path: str | Path, camera_frames: Sequence[str]) -> FreeFloatingRobot:
        """Load a URDF file; its root link becomes the free-floating base."""
        p = Path(path)
        try:
            text = p.read_text()
        except OSError as exc:
            raise ModelError(f"cannot read URDF {str(p)!r}: {exc.strerror or exc}") from exc
        return cls(text, camera_frames, name=p.stem)

    # -- configurations -----------------------------------------------------------------------
    @property
    def nq(self) -> int:
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        return int(self.model.nv)

    def configuration(
        self,
        theta: Sequence[float] | np.ndarray,
        base_position: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0),
        base_quaternion: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0, 1.0),
    ) -> np.ndarray:
        """Pinocchio configuration from joint angles [rad], base position [m] (world) and base
        orientation quaternion ``[x, y, z, w]`` (world from base; normalised here)."""
        theta = np.asarray(theta, dtype=float).reshape(-1)
        if theta.shape != (self.n_joints,):
            raise ConfigurationError(f"expected {self.n_joints} joint angles, got {theta.shape[0]}")
        quat = np.asarray(base_quaternion, dtype=float).reshape(4)
        norm = np.linalg.norm(quat)
        if not np.isfinite(norm) or norm < 1e-12:
            raise ConfigurationError("base quaternion must be finite and non-zero")
        q = np.concatenate([np.asarray(base_position, dtype=float).reshape(3), quat / norm, theta])
        if not np.all(np.isfinite(q)):
            raise ConfigurationError("configuration has non-finite entries")
        return q

    def home(self) -> np.ndarray:
        """Home configuration of the built-in robot (both arms at ``DUAL_ARM_HOME_ARM``, base
        at the origin, identity attitude); for other robots all joints at zero."""
        if self.camera_frames == DUAL_ARM_CAMERAS and self.n_joints == 14:
            return self.configuration(np.tile(DUAL_ARM_HOME_ARM, 2))
        return self.configuration(np.zeros(self.n_joints))

    def joint_angles(self, q: np.ndarray) -> np.ndarray:
        """Joint angles [rad] of a configuration."""
        return np.asarray(q)[7:]

    def integrate(self, q: np.ndarray, v: np.ndarray, dt: float) -> np.ndarray:
        """Configuration reached from ``q`` with constant velocity ``v`` for ``dt`` [s]
        (exponential map on the base, ``pin.integrate``)."""
        return pin.integrate(self.model, q, np.asarray(v) * dt)

    # -- evaluation ---------------------------------------------------------------------------
    def evaluate(self, q: np.ndarray) -> RobotState:
        """Evaluate one configuration: kinematics, camera Jacobians, mass matrix and the
        momentum maps of DESIGN section 2, each computed exactly once."""
        model, data = self.model, self._data
        q = np.array(q, dtype=float)  # owned copy
        if q.shape != (model.nq,) or not math.isfinite(q @ q):
            raise ConfigurationError(f"configuration must be {model.nq} finite numbers")
        # crba with the WORLD convention also fills the joint Jacobians used by getFrameJacobian.
        M = self._mass_matrix(q, pin.Convention.WORLD)
        pin.updateFramePlacements(model, data)
        ids = self._camera_ids
        H = np.array([data.oMf[fid].homogeneous for fid in ids])  # copies: oMf holds views
        J = np.concatenate(
            [pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL) for fid in ids]
        )
        # the momentum maps and all cameras' generalized Jacobians J_g = J_m + J_b base_map
        base_map, rot_inertia, coupling, G, ok = _momentum_maps(M, J)
        if not ok:
            raise NumericalError("the base inertia block H_b is singular")
        for a in (q, M, base_map, coupling, rot_inertia, H, J, G):
            a.setflags(write=False)
        k = len(ids)
        return RobotState(
            q,
            M,
            base_map,
            coupling,
            rot_inertia,
            H,
            tuple(J[6 * i : 6 * i + 6] for i in range(k)),
            tuple(G[6 * i : 6 * i + 6] for i in range(k)),
            G,
        )

    def base_map(self, q: np.ndarray) -> np.ndarray:
        """Only ``-H_b^{-1} H_bm`` (6, n) at ``q``: the base twist (base frame) per unit joint rate
        under zero momentum. Cheaper than :meth:`evaluate` (mass matrix and one Cholesky
        solve only: the same factor and solve as :func:`_momentum_maps`, bit for bit)."""
        _, X, ok = _base_solve(self._mass_matrix(q))
        if not ok:
            raise NumericalError("the base inertia block H_b is singular")
        return -X

    def _mass_matrix(self, q: np.ndarray, convention=pin.Convention.LOCAL) -> np.ndarray:
        """Joint-space mass matrix ``M(q)`` (nv, nv), symmetric (Pinocchio 3+ fills all of it;
        older bindings only the upper triangle, mirrored here)."""
        M = pin.crba(self.model, self._data, q, convention)
        return M if self._crba_full else np.triu(M) + np.triu(M, 1).T

    # -- independent checks (Pinocchio's own algorithms, for tests and verification) ----------
    def centroidal_momentum(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Total momentum ``[p; L]`` [kg m/s, kg m^2/s] about the centre of mass, world axes
        (Pinocchio's centroidal momentum)."""
        h = pin.computeCentroidalMomentum(self.model, self._data, q, v)
        return np.concatenate([h.linear, h.angular])

    def frame_velocity(self, q: np.ndarray, v: np.ndarray, frame: str) -> np.ndarray:
        """LOCAL twist ``[v; w]`` of a frame in its own axes for the full velocity ``v``."""
        fid = self._frame_id(frame)
        pin.forwardKinematics(self.model, self._data, q, v)
        return pin.getFrameVelocity(
            self.model, self._data, fid, pin.ReferenceFrame.LOCAL
        ).vector.copy()

    def frame_placement(self, q: np.ndarray, frame: str) -> pin.SE3:
        """World-from-frame placement."""
        fid = self._frame_id(frame)
        pin.framesForwardKinematics(self.model, self._data, q)
        return pin.SE3(self._data.oMf[fid])

    def camera_poses(self, q: np.ndarray) -> tuple[pin.SE3, ...]:
        """World-from-camera placements of every camera frame (one forward kinematics pass)."""
        pin.framesForwardKinematics(self.model, self._data, q)
        return tuple(pin.SE3(self._data.oMf[fid]) for fid in self._camera_ids)

    def center_of_mass(self, q: np.ndarray) -> np.ndarray:
        """Centre of mass of the whole system [m], world frame."""
        return pin.centerOfMass(self.model, self._data, q).copy()

    def _frame_id(self, frame: str) -> int:
        if not self.model.existFrame(frame):
            raise FrameNotFound(frame, self._link_names(self.model))
        return int(self.model.getFrameId(frame))

    def chain_joints(self, frame: str) -> np.ndarray:
        """Indices into ``theta`` of the joints that move ``frame`` (its arm), in order."""
        fid = self._frame_id(frame)
        joint = self.model.frames[fid].parentJoint
        support = [j for j in self.model.supports[joint] if j >= 2]  # skip universe and root
        return np.array([self.model.idx_vs[j] - 6 for j in support], dtype=np.int64)

    @cached_property
    def arm_joints(self) -> tuple[np.ndarray, ...]:
        """Joint indices of each camera's chain (one "arm" per camera)."""
        return tuple(self.chain_joints(f) for f in self.camera_frames)

    @staticmethod
    def _link_names(model: pin.Model) -> list[str]:
        return [f.name for f in model.frames if f.type == pin.FrameType.BODY]

    @cached_property
    def link_masses(self) -> dict[str, float]:
        """Mass [kg] of every link (the URDF link that each joint carries; the root link is the
        base)."""
        out = {}
        for i in range(1, self.model.njoints):
            link = next(
                (
                    f.name
                    for f in self.model.frames
                    if f.type == pin.FrameType.BODY and f.parentJoint == i
                ),
                self.model.names[i],
            )
            out[link] = float(self.model.inertias[i].mass)
        return out

    def __repr__(self) -> str:
        return (
            f"FreeFloatingRobot({self.name!r}, joints={self.n_joints}, "
            f"cameras={list(self.camera_frames)}, mass={self.total_mass:.3f} kg)"
        )


def _unbound(model: pin.Model, joints: Sequence[str]) -> None:
    """Lift the placeholder limits of :func:`as_revolute` to ``+-inf`` (position, and the rate
    where the URDF gave none) for the named joints of ``model``."""
    if not joints:
        return
    lo, hi = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
    vel = model.velocityLimit.copy()
    for name in joints:
        jid = model.getJointId(name)
        iq, iv = model.idx_qs[jid], model.idx_vs[jid]
        lo[iq], hi[iq] = -np.inf, np.inf
        if vel[iv] >= UNBOUNDED:
            vel[iv] = np.inf
    model.lowerPositionLimit, model.upperPositionLimit, model.velocityLimit = lo, hi, vel


@kernel
def _base_solve(M: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """``(U, X, ok)``: the Cholesky factor ``H_b = U^T U`` (``U`` upper triangular) of the base
    block of ``M`` and ``X = H_b^{-1} H_bm`` (6, n), by forward and back substitution; ``ok``
    false when ``H_b`` is not numerically positive definite (a pivot ``<= 0`` or not finite: a
    massless base in a user URDF, or a non-finite ``M``)."""
    n = M.shape[0] - 6
    U = np.zeros((6, 6))
    X = np.empty((6, n))
    for j in range(6):
        s = M[j, j]
        for k in range(j):
            s -= U[k, j] * U[k, j]
        if not s > 0.0 or not math.isfinite(s):
            return U, X, False
        d = math.sqrt(s)
        U[j, j] = d
        for i in range(j + 1, 6):
            t = M[j, i]
            for k in range(j):
                t -= U[k, j] * U[k, i]
            U[j, i] = t / d
    for c in range(n):  # U^T y = H_bm[:, c], then U x = y
        for i in range(6):
            t = M[i, 6 + c]
            for k in range(i):
                t -= U[k, i] * X[k, c]
            X[i, c] = t / U[i, i]
        for i in range(5, -1, -1):
            t = X[i, c]
            for k in range(i + 1, 6):
                t -= U[i, k] * X[k, c]
            X[i, c] = t / U[i, i]
    return U, X, True


@kernel
def _momentum_maps(
    M: np.ndarray, J: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool]:
    """``(base_map, S, I~_bm, G, ok)`` from the mass matrix (DESIGN section 2) and the stacked
    LOCAL camera Jacobians ``J`` (6k, nv), from one Cholesky factorisation ``H_b = U^T U`` of the
    base block (``U`` upper triangular, linear rows first; :func:`_base_solve`):

    - ``base_map = -H_b^{-1} H_bm`` (6, n): the zero-momentum base twist (base frame) per unit
      joint rate (eq. 8 in momentum form);
    - ``S`` (3, 3) [kg m^2]: the Schur complement of the linear block of ``H_b``, the inverse of
      the angular block of ``H_b^{-1}``; it is ``U_ww^T U_ww`` of the same factor;
    - ``I~_bm = -S base_map[3:]`` (3, n) [kg m^2]: the base angular velocity under zero momentum
      is ``w = -S^{-1} I~_bm theta_dot``;
    - ``G = J_m + J_b base_map`` (6k, n): every camera's generalized Jacobian.

    ``ok`` false when ``H_b`` is not numerically positive definite (the other outputs are then
    meaningless)."""
    U, X, ok = _base_solve(M)
    n = X.shape[1]
    base_map = -X
    S = np.zeros((3, 3))
    Ibm = np.zeros((3, n))
    G = np.empty((J.shape[0], n))
    if not ok:
        return base_map, S, Ibm, G, False
    for i in range(3):
        for j in range(3):
            t = 0.0
            for k in range(3):
                t += U[3 + k, 3 + i] * U[3 + k, 3 + j]
            S[i, j] = t
    for i in range(3):
        for c in range(n):
            t = 0.0
            for k in range(3):
                t += S[i, k] * X[3 + k, c]
            Ibm[i, c] = t
    for r in range(J.shape[0]):
        for c in range(n):
            t = J[r, 6 + c]
            for k in range(6):
                t += J[r, k] * base_map[k, c]
            G[r, c] = t
    return base_map, S, Ibm, G, True


def builtin_urdf(variant: str = "table1") -> str:
    """URDF text of a built-in dual-arm variant (one of :data:`BUILTIN_VARIANTS`)."""
    if variant not in BUILTIN_VARIANTS:
        raise ModelError(f"unknown robot variant {variant!r}; choose one of {BUILTIN_VARIANTS}")
    return (resources.files("reactionless.robot") / "data" / f"dual_arm_{variant}.urdf").read_text()
