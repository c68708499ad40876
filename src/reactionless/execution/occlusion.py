"""Does an arm link hide a target corner from its camera? (issue 11, item 4)

The robot's link geometry is the URDF's visual geometry as Pinocchio parses it
(``pin.buildGeomFromUrdfString``, ``VISUAL``: boxes, cylinders, spheres, meshes as coal shapes),
placed at the flown configuration (``pin.updateGeometryPlacements``). For each camera and each
corner of its target, the line of sight is the segment from the camera centre [m, world] to
the corner; it is modelled as a capsule of radius :data:`RAY_RADIUS` and a corner counts as
hidden when coal's distance between that capsule and a link's geometry is not positive.

The links of the camera's own joint body (the link the camera is mounted on, and what the URDF
parser merged into it) are left out: a lens sits on or inside its own link's geometry, which
would otherwise "hide" everything. Everything else -- the base, the other links of the same
arm, the other arm -- is checked.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from reactionless.errors import ModelError, one_line
from reactionless.robot import FreeFloatingRobot
from reactionless.servo import CameraMount

__all__ = ["RAY_RADIUS", "OcclusionCheck", "OcclusionReport"]

#: radius of the capsule that models a line of sight [m]
RAY_RADIUS = 1e-6


@dataclass
class OcclusionReport:
    """Per camera: how many checked images had at least one hidden target corner, and the
    time [s] of the first (``None`` when none)."""

    camera_names: list[str]
    occluded_samples: list[int]
    first_time_s: list[float | None]
    checked_samples: int = 0

    def record(self, t: float, hidden: Sequence[np.ndarray]) -> None:
        """Add one checked image time ``t`` [s] with each camera's hidden-corner flags."""
        self.checked_samples += 1
        for k, h in enumerate(hidden):
            if np.any(h):
                self.occluded_samples[k] += 1
                if self.first_time_s[k] is None:
                    self.first_time_s[k] = float(t)

    def to_dict(self) -> dict:
        return {
            name: {"occluded_samples": n, "first_time_s": first}
            for name, n, first in zip(
                self.camera_names, self.occluded_samples, self.first_time_s, strict=True
            )
        }


class OcclusionCheck:
    """Lines of sight from each camera to its target's corners against the link geometry."""

    def __init__(self, robot: FreeFloatingRobot, mounts: Sequence[CameraMount]):
        self.robot = robot
        self.mounts = tuple(mounts)
        try:
            visual = pin.GeometryType.VISUAL
            self.geom = pin.buildGeomFromUrdfString(robot.model, robot.urdf, visual)
        except Exception as exc:  # a mesh that cannot be found or read: any parser error
            msg = f"cannot build the link geometry: {one_line(exc)}"
            raise ModelError(msg) from exc
        self.gdata = self.geom.createData()
        self.pdata = robot.model.createData()
        model = robot.model
        self.checked: list[list[int]] = []
        for m in self.mounts:
            own = model.frames[model.getFrameId(m.frame)].parentJoint
            self.checked.append(
                [i for i, g in enumerate(self.geom.geometryObjects) if g.parentJoint != own]
            )
        self._request = coal.DistanceRequest()

    def report(self) -> OcclusionReport:
        """An empty report for these cameras."""
        n = len(self.mounts)
        return OcclusionReport([m.name for m in self.mounts], [0] * n, [None] * n)

    def hidden(self, q: np.ndarray) -> list[np.ndarray]:
        """Per camera, one flag per target corner: hidden by a link at configuration ``q``."""
        pin.updateGeometryPlacements(
            self.robot.model, self.pdata, self.geom, self.gdata, np.asarray(q, float)
        )
        poses = self.robot.camera_poses(q)
        out = []
        for k, m in enumerate(self.mounts):
            centre = poses[k].translation
            flags = np.array(
                [self._blocked(centre, c, self.checked[k]) for c in m.target.corners], dtype=bool
            )
            out.append(flags)
        return out

    def _blocked(self, a: np.ndarray, b: np.ndarray, geoms: list[int]) -> bool:
        """Whether the segment ``a``-``b`` [m, world] touches one of the geometries ``geoms``."""
        d = np.asarray(b, float) - np.asarray(a, float)
        length = float(np.linalg.norm(d))
        if length == 0.0:
            return False
        ray = coal.Capsule(RAY_RADIUS, length)
        ray_pose = coal.Transform3s(_z_to(d / length), 0.5 * (np.asarray(a) + np.asarray(b)))
        for i in geoms:
            M = self.gdata.oMg[i]
            result = coal.DistanceResult()
            g = self.geom.geometryObjects[i].geometry
            pose = coal.Transform3s(M.rotation, M.translation)
            if coal.distance(ray, ray_pose, g, pose, self._request, result) <= 0.0:
                return True
        return False


def _z_to(u: np.ndarray) -> np.ndarray:
    """A rotation whose z axis is the unit vector ``u``."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, u)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(u, x), u])
