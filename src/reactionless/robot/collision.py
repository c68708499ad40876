"""Collision geometry and clearances of a free-floating robot and its target plates (coal).

Geometry (docs/collision.md):

- **robot**: the URDF's ``<collision>`` elements, read by Pinocchio
  (``pin.buildGeomFromUrdfString(..., pin.COLLISION)``), each attached to its link. URDF has no
  capsule element: every collision **cylinder is taken as the capsule** with the same axis
  segment and radius (``coal.Capsule``: the cylinder plus two hemispherical caps, so it contains
  the cylinder; coal computes capsule distances in closed form). The built-in robot's URDF has
  a capsule of radius 0.04 m from each joint origin to the next, a 0.1 m box at each camera and
  the 0.5 m base box (``tools/make_dual_arm_urdf.py``). Boxes and spheres are used as
  given; meshes are replaced by their convex hull (``coal.Convex``: contains
  the mesh; GJK on hulls is far cheaper than mesh-mesh distances).
- **target plates**: world-fixed thin boxes (:func:`plate_box`), passed in as corner arrays, so
  this layer knows nothing of vision.

Pairs: every robot geometry against every plate, and every two robot geometries except

- two geometries of the same link or of two links joined by one URDF joint (adjacent links:
  their capsules meet at the joint by construction), and
- two geometries on the same rigid body (same Pinocchio parent joint, links joined by fixed
  joints: their distance never changes). This excludes a camera and the link it is mounted on;
- two geometries closer than :data:`HOME_CLEARANCE` (0.05 m) at the robot's home
  configuration (:meth:`FreeFloatingRobot.home`): parts in contact by design, as MoveIt's
  "default" collisions (e.g. a UR5's wrist links). None on the built-in robot (0.42 m).

Distances [m] are coal's: the smallest distance between the two shapes, negative (penetration
depth) when they intersect.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from reactionless.errors import ModelError, native_reason, native_stderr, one_line
from reactionless.robot.model import FreeFloatingRobot

__all__ = ["CollisionModel", "PLATE_THICKNESS", "plate_box", "has_collision_geometry"]

#: Thickness [m] of the thin box standing for a target plate (centred on the plate's plane).
PLATE_THICKNESS = 0.01
#: Robot pairs closer than this [m] at the robot's home configuration are not checked.
HOME_CLEARANCE = 0.05


def has_collision_geometry(urdf_text: str) -> bool:
    """Whether the URDF text has any ``<collision>`` element."""
    try:
        root = ET.fromstring(urdf_text)
    except ET.ParseError:
        return False
    return root.find("./link/collision") is not None


def plate_box(
    corners: np.ndarray, thickness: float = PLATE_THICKNESS
) -> tuple[pin.SE3, np.ndarray]:
    """World placement and half extents [m] of the thin box standing for a planar plate.

    ``corners`` (k, 3) [m], world frame. The box's x axis runs along the first edge, z along the
    plane normal (least-squares plane), and it is the polygon's bounding rectangle in those
    axes, ``thickness`` thick (exact for a rectangle)."""
    X = np.asarray(corners, dtype=float)
    c = X.mean(axis=0)
    n = np.linalg.svd(X - c)[2][2]
    e1 = X[1] - X[0]
    e1 = e1 - (e1 @ n) * n
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    R = np.column_stack([e1, e2, n])
    u = (X - c) @ R[:, :2]
    lo, hi = u.min(axis=0), u.max(axis=0)
    centre = c + R[:, :2] @ ((lo + hi) / 2)
    half = np.array([(hi[0] - lo[0]) / 2, (hi[1] - lo[1]) / 2, thickness / 2])
    return pin.SE3(R, centre), half


@dataclass(frozen=True)
class Closest:
    """The closest pair of a configuration: ``distance`` [m] between geometries ``first`` and
    ``second`` (names: URDF link name and index, or ``plate<k>``)."""

    distance: float
    first: str
    second: str


class CollisionModel:
    """Robot collision geometry plus world-fixed plates, with the pairs of the module docstring.

    Args:
        robot: the robot; its URDF's ``<collision>`` elements are its geometry.
        plates: corner arrays (k, 3) [m], world frame, one per target plate.
        plate_thickness: thickness of each plate's box [m].
        package_dirs: where meshes referenced by ``package://`` are looked up.
    """

    def __init__(
        self,
        robot: FreeFloatingRobot,
        plates: Sequence[np.ndarray] = (),
        plate_thickness: float = PLATE_THICKNESS,
        package_dirs: Sequence[str] = (),
    ):
        model = robot.model
        try:
            with native_stderr() as native:
                gm = pin.buildGeomFromUrdfString(
                    model, robot.urdf, pin.COLLISION, None, list(package_dirs)
                )
        except (RuntimeError, ValueError) as exc:
            reason = native_reason(native) or one_line(exc)
            raise ModelError(f"cannot read the URDF's collision geometry: {reason}") from exc
        geoms = pin.GeometryModel()
        links: list[str] = []
        for go in gm.geometryObjects:
            shape = go.geometry
            if isinstance(shape, coal.Cylinder):
                go = pin.GeometryObject(
                    go.name,
                    go.parentJoint,
                    go.parentFrame,
                    go.placement,
                    coal.Capsule(shape.radius, 2 * shape.halfLength),
                )
            elif isinstance(shape, coal.BVHModelBase):  # a mesh: its convex hull
                shape.buildConvexRepresentation(False)
                go = pin.GeometryObject(
                    go.name, go.parentJoint, go.parentFrame, go.placement, shape.convex
                )
            geoms.addGeometryObject(go)
            links.append(model.frames[go.parentFrame].name)
        self.n_robot = len(links)
        home = self._home_distances(robot, geoms, links)
        home_pairs = {ab for ab, d in home.items() if d < HOME_CLEARANCE}
        for k, corners in enumerate(plates):
            placement, half = plate_box(corners, plate_thickness)
            box = coal.Box(*(2 * half))
            geoms.addGeometryObject(pin.GeometryObject(f"plate{k}", 0, 0, placement, box))
        adjacent = _adjacent_links(robot.urdf)
        joints = [go.parentJoint for go in geoms.geometryObjects]
        for a in range(self.n_robot):
            for b in range(a + 1, self.n_robot):
                la, lb = links[a], links[b]
                if la == lb or frozenset((la, lb)) in adjacent or joints[a] == joints[b]:
                    continue
                if (a, b) in home_pairs:
                    continue
                geoms.addCollisionPair(pin.CollisionPair(a, b))
            for p in range(self.n_robot, geoms.ngeoms):
                geoms.addCollisionPair(pin.CollisionPair(a, p))
        self.robot = robot
        self.geometry = geoms
        self.names: tuple[str, ...] = tuple(go.name for go in geoms.geometryObjects)
        self.pairs: tuple[tuple[int, int], ...] = tuple(
            (cp.first, cp.second) for cp in geoms.collisionPairs
        )
        #: each pair's distance [m] at the robot's home configuration (``inf`` for a plate)
        self.home_distances = np.array([home.get(ab, np.inf) for ab in self.pairs])
        self.home_distances.setflags(write=False)
        self._data = model.createData()
        self._gdata = pin.GeometryData(geoms)
        self._margin: float | None = None
        self._gnear = pin.GeometryData(geoms)  # for near(): its own security margin
        self._near_margin: bytes | None = None  # the per-pair margins set (their bytes)
        # the last near() call: (q bytes, limits' bytes, result, smallest limit, limits); a
        # result without pairs also answers clear(q, margin) for any margin <= every limit
        self._near_last: (
            tuple[bytes, bytes, tuple[np.ndarray, np.ndarray, np.ndarray], float, np.ndarray] | None
        )
        self._near_last = None
        # held once: each access to a GeometryObject (or its shape) from Python copies it
        self._shapes = [go.geometry for go in geoms.geometryObjects]
        self._joints = [go.parentJoint for go in geoms.geometryObjects]

    @staticmethod
    def _home_distances(
        robot: FreeFloatingRobot, geoms: pin.GeometryModel, links: list[str]
    ) -> dict[tuple[int, int], float]:
        """Distance [m] of every two robot geometries at the robot's home configuration; those
        closer than :data:`HOME_CLEARANCE` are parts in contact or near contact by design
        (MoveIt's "default" collisions, e.g. the wrist links of a UR5), never checked."""
        probe = pin.GeometryModel()
        for go in geoms.geometryObjects:
            probe.addGeometryObject(go)
        n = len(links)
        cand = [(a, b) for a in range(n) for b in range(a + 1, n)]
        for a, b in cand:
            probe.addCollisionPair(pin.CollisionPair(a, b))
        data = robot.model.createData()
        gdata = pin.GeometryData(probe)
        pin.computeDistances(robot.model, data, probe, gdata, robot.home())
        return {
            ab: float(r.min_distance) for ab, r in zip(cand, gdata.distanceResults, strict=True)
        }

    @property
    def n_pairs(self) -> int:
        return len(self.pairs)

    def distances(self, q: np.ndarray) -> np.ndarray:
        """Distance [m] of every pair (``self.pairs`` order) at configuration ``q``."""
        if not self.pairs:
            return np.zeros(0)
        pin.computeDistances(self.robot.model, self._data, self.geometry, self._gdata, q)
        return np.array([r.min_distance for r in self._gdata.distanceResults])

    def min_distance(self, q: np.ndarray) -> float:
        """Smallest pair distance [m] at ``q`` (``inf`` without pairs)."""
        d = self.distances(q)
        return float(d.min()) if d.size else float("inf")

    def closest(self, q: np.ndarray) -> Closest:
        """The closest pair at ``q`` and its distance."""
        d = self.distances(q)
        if not d.size:
            return Closest(float("inf"), "", "")
        k = int(np.argmin(d))
        a, b = self.pairs[k]
        return Closest(float(d[k]), self.names[a], self.names[b])

    def clear(self, q: np.ndarray, margin: float) -> bool:
        """Whether every pair is at least ``margin`` [m] apart at ``q``: coal's collision test
        with ``margin`` as security margin, stopping at the first pair closer (cheaper than the
        distances).

        Once :meth:`near` has been asked with limits ``>= margin`` (the planner's clearance
        climb asks it at every evaluated state, right after this check, with the same limits),
        a new ``q`` is first answered by ``near(q, those limits)``: when it finds no pair, no
        pair is within ``margin`` either, and the climb's query is then the cached one (one
        coal pass per state instead of two; issue 13). Otherwise the collision test decides."""
        if not self.pairs:
            return True
        last = self._near_last
        if last is not None and margin <= last[3]:
            if last[0] != np.asarray(q, dtype=float).tobytes():
                self.near(q, last[4])
                last = self._near_last
                assert last is not None
            if not last[2][0].size:
                return True  # near(q, limit) found no pair closer than limit >= margin
        if self._margin != margin:
            for req in self._gdata.collisionRequests:
                req.security_margin = margin
            self._margin = margin
        return not pin.computeCollisions(
            self.robot.model, self._data, self.geometry, self._gdata, q, True
        )

    def near(
        self, q: np.ndarray, limit: float | np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The pairs closer than ``limit`` [m] at ``q``, with the gradient of their distance.
        ``limit``: one number, or one per pair (``self.pairs`` order).

        Returns ``(index, distance, gradient)``: the pairs' indices in ``self.pairs`` (k,), their
        distances [m] (k,) and ``gradient`` (k, nv), the rate of each distance per unit of the
        generalized velocity ``v = [v_b; theta_dot]`` (Pinocchio's free-flyer convention: base
        twist in the base frame), so that ``d_dot = gradient @ v``. With ``p1``, ``p2`` the
        witness points (coal's nearest points, world frame) and ``n = (p2 - p1) / d`` the unit
        vector from the first geometry to the second, ``d_dot = n . (v_p2 - v_p1)``, each
        witness point moving with its geometry's body: ``J_p = J_v - [p - o]_x J_w`` from the
        parent joint's Jacobian in world axes (origin ``o``); a plate's points do not move.
        Exact where the witness points are unique (``d > 0``; capsules against anything; two
        boxes in face contact have a kink there, and the gradient is that of the witness points
        coal returns). A collision query with ``limit`` as security margin comes first (about
        the cost of :meth:`clear`) and returns nothing at once when no pair is that close (the
        common case); distances only for the pairs it finds. The last call's result
        is kept (read-only arrays): the planner asks again at the same state, and
        :meth:`clear` answers from it when it found no pair."""
        nv = self.robot.nv
        empty = (np.zeros(0, dtype=int), np.zeros(0), np.zeros((0, nv)))
        if not self.pairs:
            return empty
        key = np.asarray(q, dtype=float).tobytes()
        limits = np.broadcast_to(np.asarray(limit, dtype=float), (len(self.pairs),))
        lkey = limits.tobytes()
        last = self._near_last
        if last is not None and last[0] == key and last[1] == lkey:
            return last[2]
        out = self._near(q, limits, lkey, empty)
        for a in out:
            a.setflags(write=False)
        self._near_last = (key, lkey, out, float(limits.min()), np.array(limits))
        return out

    def _near(self, q: np.ndarray, limits: np.ndarray, lkey: bytes, empty):
        """:meth:`near` without its cache (``limits`` per pair, ``lkey`` their bytes)."""
        nv = self.robot.nv
        model, data, gd = self.robot.model, self._data, self._gnear
        if self._near_margin != lkey:
            for req, m in zip(gd.collisionRequests, limits, strict=True):
                req.security_margin = float(m)
            self._near_margin = lkey
        # one pass over every pair (stopping at the first would not save the pass when none is
        # that close, the common case, and would need a second one when some are)
        if not pin.computeCollisions(model, data, self.geometry, gd, q, False):
            return empty
        hits = [k for k, r in enumerate(gd.collisionResults) if r.isCollision()]
        pin.computeJointJacobians(model, data, q)  # forward kinematics and joint Jacobians
        dist = np.zeros(len(hits))
        grad = np.zeros((len(hits), nv))
        shapes = self._shapes
        request = coal.DistanceRequest()  # fresh: no GJK guess cached from earlier queries, so
        # the distances depend on q alone (Pinocchio's per-pair requests warm-start GJK from the
        # previous query: 1e-15 m differences that the search amplifies)
        for i, k in enumerate(hits):
            a, b = self.pairs[k]
            r = coal.DistanceResult()
            coal.distance(shapes[a], _transform(gd.oMg[a]), shapes[b], _transform(gd.oMg[b]),
                          request, r)  # fmt: skip
            d = float(r.min_distance)
            dist[i] = d
            if d <= 0.0:
                continue  # in contact: no unique direction (the planner never gets there)
            p1, p2 = np.array(r.getNearestPoint1()), np.array(r.getNearestPoint2())
            n = (p2 - p1) / np.linalg.norm(p2 - p1)
            grad[i] = n @ (self._point_jacobian(b, p2) - self._point_jacobian(a, p1))
        idx = np.array(hits, dtype=int)
        keep = dist < limits[idx]  # coal's margin test is inclusive of the margin itself
        return idx[keep], dist[keep], grad[keep]

    def _point_jacobian(self, g: int, p: np.ndarray) -> np.ndarray:
        """Linear velocity (3, nv) [m/s per unit of ``v``] of the world point ``p`` moving with
        geometry ``g`` (world axes), after ``computeJointJacobians``; zero for a plate."""
        joint = self._joints[g]
        if joint == 0:
            return np.zeros((3, self.robot.nv))
        model, data = self.robot.model, self._data
        J = pin.getJointJacobian(model, data, joint, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        r = p - data.oMi[joint].translation
        return J[:3] - pin.skew(r) @ J[3:]


def _transform(M: pin.SE3) -> coal.Transform3s:
    return coal.Transform3s(M.rotation, M.translation)


def _adjacent_links(urdf_text: str) -> set[frozenset[str]]:
    """Pairs of link names joined by one URDF joint."""
    root = ET.fromstring(urdf_text)
    out = set()
    for j in root.findall("joint"):
        p, c = j.find("parent"), j.find("child")
        if p is not None and c is not None:
            out.add(frozenset((p.get("link", ""), c.get("link", ""))))
    return out


def _joint_is_prismatic(model: pin.Model, j: int) -> bool:
    return "Prismatic" in model.joints[j].shortname()


def _reach(model: pin.Model, j: int, k: int) -> float | None:
    """Configuration-independent bound [m] on the distance from the origin of joint ``j`` to
    the origin of joint ``k`` (``k`` at or below ``j``; ``None`` when ``k`` is not below ``j``):
    the sum of the joint placement offsets on the path, plus the travel range of the prismatic
    joints on it (triangle inequality)."""
    total = 0.0
    while k != j:
        if k <= 0:
            return None
        total += float(np.linalg.norm(model.jointPlacements[k].translation))
        if _joint_is_prismatic(model, k):
            iq = model.idx_qs[k]
            lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
            total += float(max(abs(lo), abs(hi)))
        k = model.parents[k]
    return total


def speed_coefficients(cm: CollisionModel) -> np.ndarray:
    """Bounds on how fast the pair distances can change (docs/collision.md, "Between samples").

    Returns ``W`` (n_pairs, n_joints) [m/rad]: while the joint rates stay below ``r`` [rad/s]
    (per joint, absolute values), every pair distance changes at most at ``W @ r`` [m/s] under
    zero momentum (linear and angular), whatever the configuration.

    - A point of a geometry on link ``g`` moves relative to the base at most at ``sum_j
      |theta_dot_j| L_gj``, ``L_gj`` the configuration-independent reach from joint ``j`` to
      the geometry (joint offsets along the chain plus the geometry's bounding sphere; 1 for a
      prismatic joint; 0 when ``j`` does not move ``g``).
    - Two robot geometries: their distance depends on the joint angles only (the base moves both
      alike): ``W_j = L_aj + L_bj``.
    - A robot geometry and a plate: zero linear momentum keeps the centre of mass fixed, so
      ``p = c + R_b (r(theta) - c_rel(theta))``, and ``|d/dt c_rel| <= sum_j |theta_dot_j|
      K_j``, ``K_j = sum_i (m_i / M) L_ij`` over the bodies ``i`` joint ``j`` moves (``L_ij``:
      the reach to body ``i``'s centre of mass). Zero angular momentum bounds the base rate:
      ``I_locked w_b = -h_rel`` with ``I_locked >= lambda_min(I_base)`` and ``|h_rel| <= sum_j
      |theta_dot_j| sum_i (lambda_max(I_i) + 2 R m_i L_ij)``, so ``|w_b| <= sum_j
      |theta_dot_j| Omega_j``; it moves the point by at most ``|w_b| 2 R``, ``R`` the reach of
      every geometry and centre of mass from the base origin. ``W_j = L_gj + K_j + 2 R
      Omega_j``."""
    robot = cm.robot
    model = robot.model
    n = robot.n_joints
    jid = list(range(2, model.njoints))  # the joints below the free-flyer root
    col = {k: model.idx_vs[k] - 6 for k in jid}

    def levers(joint: int, offset: float) -> np.ndarray:
        """L_j (n,) for a point ``offset`` [m] from the origin of Pinocchio joint ``joint``."""
        out = np.zeros(n)
        for k in jid:
            r = _reach(model, k, joint)
            if r is not None:
                out[col[k]] = 1.0 if _joint_is_prismatic(model, k) else r + offset
        return out

    def turns(joint: int) -> np.ndarray:
        """1 for each revolute joint that rotates the body of ``joint``."""
        out = np.zeros(n)
        for k in jid:
            if _reach(model, k, joint) is not None and not _joint_is_prismatic(model, k):
                out[col[k]] = 1.0
        return out

    geo = []
    R = 0.0
    for go in cm.geometry.geometryObjects[: cm.n_robot]:
        shape = go.geometry
        shape.computeLocalAABB()
        centre = go.placement.translation + go.placement.rotation @ np.asarray(shape.aabb_center)
        off = float(np.linalg.norm(centre) + shape.aabb_radius)
        geo.append(levers(go.parentJoint, off))
        R = max(R, (_reach(model, 1, go.parentJoint) or 0.0) + off)
    for i in range(1, model.njoints):
        R = max(R, (_reach(model, 1, i) or 0.0) + float(np.linalg.norm(model.inertias[i].lever)))
    M = float(sum(model.inertias[k].mass for k in range(1, model.njoints)))
    K = np.zeros(n)
    H = np.zeros(n)
    for i in jid:
        Y = model.inertias[i]
        L = levers(i, float(np.linalg.norm(Y.lever)))
        K += (Y.mass / M) * L
        H += float(np.linalg.eigvalsh(Y.inertia).max()) * turns(i) + 2 * R * Y.mass * L
    base_min = float(np.linalg.eigvalsh(model.inertias[1].inertia).min())
    omega = H / base_min if base_min > 0 else np.full(n, np.inf)
    W = np.zeros((cm.n_pairs, n))
    for p, (a, b) in enumerate(cm.pairs):
        W[p] = geo[a] + (geo[b] if b < cm.n_robot else K + 2 * R * omega)
    return W
