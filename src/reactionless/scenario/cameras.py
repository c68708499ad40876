"""The ``[[cameras]]`` tables (intrinsics and target of each camera) and the features they give."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from reactionless.errors import ReactionlessError, ScenarioError, one_line
from reactionless.scenario.fields import CAMERA_KEYS, FEATURE_KEYS, TARGET_KEYS, Fields, show
from reactionless.servo import CameraMount
from reactionless.vision import FeatureSpec, PinholeCamera, PlanarTarget, polygon_moments


def camera_tables(c: Fields, cams: Any) -> tuple[list[dict], list[str]]:
    """The ``[[cameras]]`` tables, keys checked, and their robot frames in camera order."""
    if not isinstance(cams, list) or not cams:
        raise c.fail(
            "cameras", f"expected a non-empty array of tables [[cameras]], got {show(cams)}"
        )
    frames = []
    for i, cam in enumerate(cams):
        c.table(cam, f"cameras[{i}]", CAMERA_KEYS, ("name", "frame", "target"))
        frames.append(c.string(cam["frame"], f"cameras[{i}].frame"))
    return cams, frames


def cameras_section(c: Fields, cams: list[dict], frames: list[str]) -> tuple[CameraMount, ...]:
    """One mount per camera table: its name (unique), intrinsics [px] (defaults of
    :meth:`PinholeCamera.default`) and world-fixed target [m]."""
    mounts = []
    default = PinholeCamera.default()
    for i, cam in enumerate(cams):
        key = f"cameras[{i}]"
        cname = c.string(cam["name"], f"{key}.name")
        intr = {}
        for k in ("fx", "fy", "cx", "cy", "width", "height"):
            v = cam.get(k, getattr(default, k))
            intr[k] = c.number(v, f"{key}.{k}")
            if k in ("width", "height") and not (intr[k] > 0 and intr[k] == int(intr[k])):
                raise c.fail(f"{key}.{k}", f"expected a whole number of pixels > 0, got {v}")
            if k in ("fx", "fy") and not intr[k] > 0:
                raise c.fail(f"{key}.{k}", f"expected a focal length > 0 [px], got {v}")
        try:
            camera = PinholeCamera(
                intr["fx"],
                intr["fy"],
                intr["cx"],
                intr["cy"],
                int(intr["width"]),
                int(intr["height"]),
            )
        except ReactionlessError as exc:
            raise c.fail(key, one_line(exc)) from exc
        target = target_table(c, cam["target"], f"{key}.target")
        mounts.append(CameraMount(cname, frames[i], camera, target))
    names = [m.name for m in mounts]
    if len(set(names)) != len(names):
        raise c.fail("cameras", f"camera names must be unique, got {names}")
    return tuple(mounts)


def camera_features(
    c: Fields,
    table: Any,
    cams: list[dict],
    mounts: tuple[CameraMount, ...],
    count: int | None = None,
    capacity: int | None = None,
) -> tuple[FeatureSpec, ...]:
    """The feature spec of each camera, in camera order.

    - A camera's own list, ``features = ["centroid", "area"(, "orientation")(, "corner")]`` in
      its ``[[cameras]]`` table (with ``corner = i``, default ``[features].corner`` or 0), sets
      its features; it overrides ``[features].count``.
    - A camera without a list gets its share of ``[features].count``: the count is the total
      over the N cameras, 3N (``[xg, yg, a]`` each) or 5N (plus corner ``[features].corner``),
      so 6 or 10 for two cameras as in files written before per-camera lists existed, 3 or 5
      for one camera; without ``count`` either, ``["centroid", "area"]``.
    - ``count`` (the command line's ``--features``, 3N or 5N) overrides the file: every camera
      gets its share of it, lists or not.

    The total must fit the reactionless null space, ``capacity`` features
    (:meth:`EyeInHandSystem.feature_capacity`, when given). ``cams`` are the ``[[cameras]]``
    tables and ``mounts`` the cameras built from them (their targets bound the corner index; an
    orientation needs a target with a principal axis).
    """
    ft = c.table(table, "features", FEATURE_KEYS)
    default_corner = c.integer(ft.get("corner", 0), "features.corner", 0)
    override = count is not None  # --features: every camera its share, lists or not
    listed = not override and any("features" in cam for cam in cams)
    n_cams = len(cams)
    allowed = (3 * n_cams, 5 * n_cams)
    count_key = "--features" if override else "features.count"
    if count is None and "count" in ft:
        count = ft["count"]
    if count is not None and (
        isinstance(count, bool) or not isinstance(count, int) or count not in allowed
    ):
        raise c.fail(
            count_key,
            f"expected {allowed[0]} or {allowed[1]} (3 or 5 features per camera, "
            f"{n_cams} camera(s)), got {show(count)}; or give each [[cameras]] its own "
            "features = [...]",
        )
    share = FeatureSpec()
    if count is not None:
        share = FeatureSpec(None if count == allowed[0] else default_corner)
    specs = []
    for i, (cam, m) in enumerate(zip(cams, mounts, strict=True)):
        key = f"cameras[{i}]"
        if listed and "features" in cam:
            kinds = cam["features"]
            if not isinstance(kinds, list):
                raise c.fail(f"{key}.features", f"expected a list of strings, got {show(kinds)}")
            corner = (
                c.integer(cam["corner"], f"{key}.corner", 0)
                if "corner" in cam
                else (default_corner if "corner" in kinds else None)
            )
            try:
                spec = FeatureSpec.from_kinds(kinds, corner)
            except ReactionlessError as exc:
                raise c.fail(f"{key}.features", one_line(exc)) from exc
            corner_key = f"{key}.corner" if "corner" in cam else "features.corner"
        else:
            spec = share
            if "corner" in cam and not override:
                raise c.fail(
                    f"{key}.corner",
                    "give it with the camera's own features list, one that has 'corner'",
                )
            corner_key = "features.corner"
        if spec.corner is not None and spec.corner >= m.target.n_corners:
            raise c.fail(
                corner_key,
                f"expected an index below {m.target.n_corners} ({key}.target has "
                f"{m.target.n_corners} corners), got {spec.corner}",
            )
        if spec.orientation and _isotropic(m.target):
            raise c.fail(
                f"{key}.features",
                "'orientation' needs a target with a principal axis; this target's second "
                "moments are equal in every direction (a square or a regular polygon)",
            )
        specs.append(spec)
    total = sum(sp.size for sp in specs)
    if capacity is not None and total > capacity:
        sizes = " + ".join(str(sp.size) for sp in specs)
        raise c.fail(
            "cameras" if listed else count_key,
            f"{total} features in all ({sizes}) exceed the {capacity} dimensions of the "
            f"reactionless null space ({capacity + 3} joints - 3)",
        )
    return tuple(specs)


def _isotropic(target: PlanarTarget, rtol: float = 1e-6) -> bool:
    """Whether the target polygon's in-plane second moments are the same in every direction
    (its image then has no orientation when seen face-on)."""
    P = target.corners - target.corners.mean(axis=0)
    e1 = P[int(np.argmax(np.linalg.norm(P, axis=1)))]
    e1 = e1 / np.linalg.norm(e1)
    e2 = np.cross(target.normal, e1)
    m = polygon_moments(np.column_stack([P @ e1, P @ e2]))
    return bool(math.hypot(m.mu20 - m.mu02, 2.0 * m.mu11) <= rtol * (m.mu20 + m.mu02))


def target_table(c: Fields, t: Any, key: str) -> PlanarTarget:
    """A camera's ``target``: a rectangle ``{center, normal, width, height[, up]}`` or a polygon
    ``{corners}`` in world coordinates [m]."""
    c.table(t, key, TARGET_KEYS)
    try:
        if "corners" in t:
            if set(t) - {"corners"}:
                raise c.fail(key, "give either 'corners' or 'center/normal/width/height[/up]'")
            if not isinstance(t["corners"], list) or len(t["corners"]) < 3:
                raise c.fail(
                    f"{key}.corners",
                    f"expected a list of at least 3 points [x, y, z], got {show(t['corners'])}"
                    + (f" of {len(t['corners'])}" if isinstance(t["corners"], list) else ""),
                )
            corners = np.array(
                [c.vector(p, f"{key}.corners[{i}]", 3) for i, p in enumerate(t["corners"])]
            )
            return PlanarTarget(corners)
        for k in ("center", "normal", "width", "height"):
            if k not in t:
                raise c.fail(
                    f"{key}.{k}",
                    "missing key; expected center, normal, width and height (or corners)",
                )
        return PlanarTarget.rectangle(
            c.vector(t["center"], f"{key}.center", 3),
            c.vector(t["normal"], f"{key}.normal", 3),
            c.number(t["width"], f"{key}.width", positive=True),
            c.number(t["height"], f"{key}.height", positive=True),
            c.vector(t.get("up", [0.0, 0.0, 1.0]), f"{key}.up", 3),
        )
    except ScenarioError:
        raise
    except ReactionlessError as exc:
        raise c.fail(key, one_line(exc)) from exc
