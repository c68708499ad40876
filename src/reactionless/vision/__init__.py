"""Vision layer: pinhole cameras, planar targets, image moments, features and interaction matrices.

Contract (DESIGN.md sections 1 and 3):

- Camera frame: ``z`` the optical axis (towards the scene), ``x`` image right, ``y`` image down.
  Pixels ``u = f_x X/Z + c_x``, ``v = f_y Y/Z + c_y`` [px]; pixel centres at integer ``(u, v)``,
  the image covers ``[-0.5, width - 0.5] x [-0.5, height - 0.5]`` [px].
- Camera pose: ``oMc`` (``pin.SE3``), world from camera, ``X_world = R X_cam + p``.
- Camera twist: Pinocchio LOCAL, ``[v; w]`` (linear velocity of the camera origin, angular
  velocity), both in the camera frame. Every interaction matrix ``L`` (m x 6) gives
  ``s_dot = L [v; w]``; to first order ``s(oMc * exp6(dt [v; w])) - s(oMc) = L [v; w] dt``.
- Features per camera, pixel units: ``[xg, yg, a]`` (centroid [px], area ``m00`` [px^2]), then
  with ``FeatureSpec(orientation=True)`` the orientation ``alpha`` [rad] (in pixels, continuous
  along a motion given the previous value), then with ``FeatureSpec(corner=i)`` corner ``i``
  ``[p_i.x, p_i.y]`` [px]; named ``"<camera>.xg"``, ..., ``"<camera>.alpha"``, ...
- Moments are exact for the projected polygon (Green's theorem), computed in normalised
  coordinates and converted; interaction matrices from Chaumette, "Image moments: a general and
  useful set of features for visual servoing", IEEE T-RO 20(4), 2004.
- ``observe`` never raises on a bad view: it flags ``in_front`` (all ``Z > 0``), ``in_image`` (all
  corners inside the image) and ``visible``; invalid input (cameras, targets, specs) raises
  :class:`reactionless.errors.VisionError`.

This package imports only numpy, OpenCV and Pinocchio's ``SE3`` type; never robot, servo or
planner.
"""

from reactionless.vision.camera import PinholeCamera
from reactionless.vision.features import (
    FEATURE_KINDS,
    VALID_FEATURE_LISTS,
    FeatureSpec,
    feature_scale,
    feature_slices,
    specs_from_names,
)
from reactionless.vision.interaction import (
    moment_interaction,
    orientation_interaction,
    plane_coefficients,
    point_interaction,
    raw_moment_interaction,
    to_pixels,
)
from reactionless.vision.moments import (
    Moments,
    image_moments,
    orientation,
    polygon_moments,
    raw_moments_3,
    unwrap_half_turn,
)
from reactionless.vision.render import render_polygon
from reactionless.vision.target import AREA_RTOL, EDGE_RTOL, PLANARITY_RTOL, PlanarTarget
from reactionless.vision.views import Z_MIN, Observation, Views, observe

__all__ = [
    "PinholeCamera",
    "PlanarTarget",
    "PLANARITY_RTOL",
    "EDGE_RTOL",
    "AREA_RTOL",
    "Moments",
    "polygon_moments",
    "image_moments",
    "raw_moments_3",
    "orientation",
    "unwrap_half_turn",
    "render_polygon",
    "FEATURE_KINDS",
    "VALID_FEATURE_LISTS",
    "FeatureSpec",
    "Observation",
    "feature_scale",
    "feature_slices",
    "specs_from_names",
    "observe",
    "Views",
    "Z_MIN",
    "point_interaction",
    "moment_interaction",
    "raw_moment_interaction",
    "orientation_interaction",
    "plane_coefficients",
    "to_pixels",
]
