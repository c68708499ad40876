"""The ``[[cameras]]`` tables (intrinsics and target of each camera) and the features they give."""

from __future__ import annotations

from typing import Any

import numpy as np

from reactionless.errors import ReactionlessError, ScenarioError, one_line
from reactionless.scenario.fields import CAMERA_KEYS, FEATURE_KEYS, TARGET_KEYS, Fields, show
from reactionless.servo import CameraMount
from reactionless.vision import FeatureSpec, PinholeCamera, PlanarTarget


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
) -> tuple[FeatureSpec, ...]:
    """The feature spec of each camera, in camera order.

    ``table`` is the scenario's ``[features]`` (``count`` 6 or 10 in all, split evenly over the
    cameras into 3 ``[xg, yg, a]`` or 5 with corner ``corner`` of the target); ``count`` (the
    command line's ``--features``) overrides the file's. ``cams`` are the ``[[cameras]]`` tables
    and ``mounts`` the cameras built from them (their targets bound the corner index).
    """
    ft = c.table(table, "features", FEATURE_KEYS)
    if count is None:
        count = ft.get("count", 6)
        if isinstance(count, bool) or not isinstance(count, int) or count not in (6, 10):
            raise c.fail("features.count", f"expected 6 or 10, got {show(count)}")
    per_cam, rem = divmod(int(count), len(cams))
    if rem or per_cam not in (3, 5):
        raise c.fail(
            "features.count",
            f"{count} features do not split into 3 or 5 per camera over {len(cams)} camera(s)",
        )
    corner = c.integer(ft.get("corner", 0), "features.corner", 0)
    spec = FeatureSpec(None if per_cam == 3 else corner)
    for i, m in enumerate(mounts):
        if spec.corner is not None and spec.corner >= m.target.n_corners:
            raise c.fail(
                "features.corner",
                f"expected an index below {m.target.n_corners} (cameras[{i}].target has "
                f"{m.target.n_corners} corners), got {spec.corner}",
            )
    return tuple(spec for _ in mounts)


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
