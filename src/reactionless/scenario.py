"""Scenarios: the files users edit (TOML), turned into a servoing problem.

A scenario names the robot (built-in or a URDF path, relative to the file), the cameras (frame,
intrinsics, image size and world-fixed target polygon of each), the initial configuration (at
rest), the desired image (features, or a desired joint configuration from which they follow) and
planner options. ``docs/scenarios.md`` documents the format and the shipped scenarios.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from reactionless.errors import ReactionlessError, ScenarioError
from reactionless.planner.options import PlannerOptions
from reactionless.robot import BUILTIN_VARIANTS, FreeFloatingRobot
from reactionless.servo import CameraMount, EyeInHandSystem, PinvPolicy, ReactionlessLaw
from reactionless.vision import FeatureSpec, PinholeCamera, PlanarTarget

__all__ = [
    "Scenario",
    "builtin_scenarios",
    "load_scenario",
    "scenario_text",
    "desired_configuration",
]

TOP_KEYS = (
    "name",
    "description",
    "nature",
    "robot",
    "features",
    "cameras",
    "initial",
    "desired",
    "planner",
    "law",
)
ROBOT_KEYS = ("builtin", "urdf")
FEATURE_KEYS = ("count", "corner")
CAMERA_KEYS = ("name", "frame", "fx", "fy", "cx", "cy", "width", "height", "target")
TARGET_KEYS = ("corners", "center", "normal", "width", "height", "up")
INITIAL_KEYS = ("joint_positions", "base_position", "base_quaternion")
DESIRED_KEYS = ("joint_positions", "features")
LAW_KEYS = ("rtol", "damping")


@dataclass(frozen=True, eq=False)
class Scenario:
    """A loaded, validated scenario.

    Attributes:
        name, description, nature: from the file.
        source: where it came from (file path or ``builtin:<name>``).
        robot: the free-floating robot, camera frames in camera order.
        mounts: the cameras with their targets.
        spec: feature choice (6 or 10 features in all).
        q_init: initial configuration (Pinocchio form), at rest.
        desired_theta: desired joint angles [rad] when the desired image is given that way.
        desired_features: the desired feature vector ``s_d`` [px, px^2].
        options: planner options (file's ``[planner]`` table over the defaults).
        data: the scenario as loaded (plain TOML data, for plan files).
    """

    name: str
    description: str
    nature: str
    source: str
    robot: FreeFloatingRobot
    mounts: tuple[CameraMount, ...]
    spec: FeatureSpec
    q_init: np.ndarray
    desired_theta: np.ndarray | None
    desired_features: np.ndarray
    options: PlannerOptions
    law: ReactionlessLaw
    data: dict[str, Any] = field(repr=False)

    @property
    def n_features(self) -> int:
        return self.spec.size * len(self.mounts)

    def system(self) -> EyeInHandSystem:
        return EyeInHandSystem(self.robot, self.mounts, self.spec, self.law)


def builtin_scenarios() -> list[str]:
    """Names of the scenarios shipped with the package."""
    root = resources.files("reactionless") / "scenarios"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def scenario_text(name_or_path: str) -> tuple[str, str, Path | None]:
    """``(text, source, directory)`` of a built-in scenario name or a scenario file path."""
    if name_or_path in builtin_scenarios():
        text = (resources.files("reactionless") / "scenarios" / f"{name_or_path}.toml").read_text()
        return text, f"builtin:{name_or_path}", None
    p = Path(name_or_path)
    if not p.suffix and not p.exists():
        close = difflib.get_close_matches(name_or_path, builtin_scenarios(), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ScenarioError(
            f"no scenario {name_or_path!r}: not a built-in ({', '.join(builtin_scenarios())}) "
            f"nor a file{hint}"
        )
    try:
        return p.read_text(), str(p), p.resolve().parent
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(
            f"{p}: cannot read scenario: {getattr(exc, 'strerror', None) or exc}"
        ) from exc


def load_scenario(name_or_path: str, features: int | None = None) -> Scenario:
    """Load and validate a scenario; ``features`` (6 or 10) overrides the file's count."""
    text, source, folder = scenario_text(name_or_path)
    where = source
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{where}: not valid TOML: {exc}") from exc
    return _build(data, where, folder, features)


# -- validation helpers -------------------------------------------------------------------------
class _Ctx:
    def __init__(self, where: str):
        self.where = where

    def fail(self, key: str, msg: str) -> ScenarioError:
        return ScenarioError(f"{self.where}: {key}: {msg}")

    def table(
        self, d: Any, key: str, allowed: tuple[str, ...], required: tuple[str, ...] = ()
    ) -> dict:
        if not isinstance(d, dict):
            raise self.fail(key, f"expected a table, got {_tname(d)}")
        for k in d:
            if k not in allowed:
                close = difflib.get_close_matches(k, allowed, n=1)
                hint = (
                    f"; did you mean {close[0]!r}?"
                    if close
                    else f"; expected one of {', '.join(allowed)}"
                )
                raise self.fail(_join(key, k), f"unknown key{hint}")
        for k in required:
            if k not in d:
                raise self.fail(_join(key, k), "missing key")
        return d

    def number(self, v: Any, key: str, positive: bool = False) -> float:
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.fail(key, f"expected a number, got {_tname(v)}")
        if not math.isfinite(v):
            raise self.fail(key, f"expected a finite number, got {v}")
        if positive and v <= 0:
            raise self.fail(key, f"expected a number > 0, got {v}")
        return float(v)

    def vector(self, v: Any, key: str, n: int | None = None) -> np.ndarray:
        if not isinstance(v, list):
            raise self.fail(key, f"expected a list of numbers, got {_tname(v)}")
        if n is not None and len(v) != n:
            raise self.fail(key, f"expected {n} numbers, got {len(v)}")
        return np.array([self.number(x, f"{key}[{i}]") for i, x in enumerate(v)])

    def string(self, v: Any, key: str) -> str:
        if not isinstance(v, str) or not v:
            raise self.fail(key, f"expected a non-empty string, got {_tname(v)}")
        return v


def _tname(v: Any) -> str:
    return {dict: "a table", list: "a list", str: "a string", bool: "a boolean"}.get(
        type(v), type(v).__name__
    )


def _join(a: str, b: str) -> str:
    return f"{a}.{b}" if a else b


def _build(data: dict, where: str, folder: Path | None, features: int | None) -> Scenario:
    c = _Ctx(where)
    c.table(data, "", TOP_KEYS, ("robot", "cameras", "initial", "desired"))
    name = c.string(data.get("name", Path(where).stem), "name")
    description = str(data.get("description", ""))
    nature = str(data.get("nature", ""))

    # robot
    rt = c.table(data["robot"], "robot", ROBOT_KEYS)
    if ("builtin" in rt) == ("urdf" in rt):
        raise c.fail("robot", "give exactly one of 'builtin' or 'urdf'")
    cams = data["cameras"]
    if not isinstance(cams, list) or not cams:
        raise c.fail("cameras", "expected a non-empty array of tables [[cameras]]")
    frames = []
    for i, cam in enumerate(cams):
        c.table(cam, f"cameras[{i}]", CAMERA_KEYS, ("name", "frame", "target"))
        frames.append(c.string(cam["frame"], f"cameras[{i}].frame"))
    try:
        if "builtin" in rt:
            variant = c.string(rt["builtin"], "robot.builtin")
            if variant not in BUILTIN_VARIANTS:
                raise c.fail(
                    "robot.builtin",
                    f"expected one of {', '.join(BUILTIN_VARIANTS)}, got {variant!r}",
                )
            robot = FreeFloatingRobot.builtin(variant)
            if tuple(frames) != robot.camera_frames:
                robot = FreeFloatingRobot(robot.urdf, frames, name=robot.name)
        else:
            upath = Path(c.string(rt["urdf"], "robot.urdf"))
            if not upath.is_absolute() and folder is not None:
                upath = folder / upath
            robot = FreeFloatingRobot.from_urdf(upath, frames)
    except ScenarioError:
        raise
    except ReactionlessError as exc:
        raise c.fail("robot", str(exc)) from exc

    # features
    ft = c.table(data.get("features", {}), "features", FEATURE_KEYS)
    count = ft.get("count", 6) if features is None else features
    if isinstance(count, bool) or count not in (6, 10):
        raise c.fail("features.count", f"expected 6 or 10, got {count!r}")
    if len(cams) != 2 and features is not None:
        pass
    per_cam, rem = divmod(int(count), len(cams))
    if rem or per_cam not in (3, 5):
        raise c.fail(
            "features.count",
            f"{count} features do not split into 3 or 5 per camera over {len(cams)} cameras",
        )
    corner = ft.get("corner", 0)
    if isinstance(corner, bool) or not isinstance(corner, int) or corner < 0:
        raise c.fail("features.corner", f"expected an integer >= 0, got {corner!r}")
    spec = FeatureSpec(None if per_cam == 3 else corner)

    # cameras
    mounts = []
    default = PinholeCamera.default()
    for i, cam in enumerate(cams):
        key = f"cameras[{i}]"
        cname = c.string(cam["name"], f"{key}.name")
        intr = {}
        for k in ("fx", "fy", "cx", "cy", "width", "height"):
            v = cam.get(k, getattr(default, k))
            intr[k] = c.number(v, f"{key}.{k}", positive=k in ("fx", "fy", "width", "height"))
            if k in ("width", "height") and intr[k] != int(intr[k]):
                raise c.fail(f"{key}.{k}", f"expected a whole number of pixels, got {v}")
        try:
            camera = PinholeCamera(**intr)
        except ReactionlessError as exc:
            raise c.fail(key, str(exc)) from exc
        target = _target(c, cam["target"], f"{key}.target")
        if spec.corner is not None and spec.corner >= target.n_corners:
            raise c.fail(
                "features.corner",
                f"corner {spec.corner} but {key}.target has {target.n_corners} corners",
            )
        mounts.append(CameraMount(cname, frames[i], camera, target))
    names = [m.name for m in mounts]
    if len(set(names)) != len(names):
        raise c.fail("cameras", f"camera names must be unique, got {names}")

    # initial configuration
    it = c.table(data["initial"], "initial", INITIAL_KEYS, ("joint_positions",))
    theta0 = c.vector(it["joint_positions"], "initial.joint_positions", robot.n_joints)
    p0 = c.vector(it.get("base_position", [0.0, 0.0, 0.0]), "initial.base_position", 3)
    quat0 = c.vector(it.get("base_quaternion", [0.0, 0.0, 0.0, 1.0]), "initial.base_quaternion", 4)
    if np.linalg.norm(quat0) < 1e-9:
        raise c.fail("initial.base_quaternion", "must not be zero")
    if np.any(theta0 < robot.lower) or np.any(theta0 > robot.upper):
        j = int(np.argmax((theta0 < robot.lower) | (theta0 > robot.upper)))
        raise c.fail(
            f"initial.joint_positions[{j}]",
            f"{theta0[j]:.6g} rad outside the joint limits "
            f"[{robot.lower[j]:.6g}, {robot.upper[j]:.6g}]",
        )
    q_init = robot.configuration(theta0, p0, quat0)

    # law and options
    lt = c.table(data.get("law", {}), "law", LAW_KEYS)
    try:
        law = ReactionlessLaw(PinvPolicy(**{k: c.number(v, f"law.{k}") for k, v in lt.items()}))
        options = PlannerOptions.from_dict(
            c.table(data.get("planner", {}), "planner", _option_names())
        )
    except ScenarioError:
        raise
    except ReactionlessError as exc:
        raise ScenarioError(f"{where}: {exc}") from exc

    mounts_t = tuple(mounts)
    system = EyeInHandSystem(robot, mounts_t, spec, law)

    # desired image
    dt_ = c.table(data["desired"], "desired", DESIRED_KEYS)
    if ("joint_positions" in dt_) == ("features" in dt_):
        raise c.fail("desired", "give exactly one of 'joint_positions' or 'features'")
    desired_theta = None
    if "joint_positions" in dt_:
        desired_theta = c.vector(dt_["joint_positions"], "desired.joint_positions", robot.n_joints)
        if np.any(desired_theta < robot.lower) or np.any(desired_theta > robot.upper):
            raise c.fail("desired.joint_positions", "outside the joint limits")
        q_d = desired_configuration(robot, q_init, desired_theta)
        s_d = system.features(q_d)
        obs = system.observe([robot.frame_placement(q_d, m.frame) for m in mounts_t])
        for m, o in zip(mounts_t, obs, strict=True):
            if not o.visible:
                raise c.fail(
                    "desired.joint_positions",
                    f"target of camera {m.name!r} not fully in view at the desired configuration",
                )
    else:
        s_d = c.vector(dt_["features"], "desired.features", system.m)
        for m, sl in zip(mounts_t, system.camera_slices(), strict=True):
            xg, yg, a = s_d[sl][:3]
            if not (m.camera.contains(np.array([[xg, yg]]))[0] and a > 0):
                raise c.fail(
                    "desired.features",
                    f"camera {m.name!r}: centroid outside the image or area <= 0",
                )

    # the start must be valid
    st = system.evaluate(q_init)
    for m, o in zip(mounts_t, st.observations, strict=True):
        if not o.in_front:
            raise c.fail(
                "initial", f"target of camera {m.name!r} is behind the camera at the start"
            )
        if not o.in_image:
            raise c.fail(
                "initial", f"target of camera {m.name!r} is not fully inside the image at the start"
            )
    if st.mu < options.mu_min:
        raise c.fail(
            "initial",
            f"singularity index mu = {st.mu:.4g} below planner.mu_min = "
            f"{options.mu_min:.4g} at the start",
        )

    return Scenario(
        name=name,
        description=description,
        nature=nature,
        source=where,
        robot=robot,
        mounts=mounts_t,
        spec=spec,
        q_init=q_init,
        desired_theta=desired_theta,
        desired_features=s_d,
        options=options,
        law=law,
        data=data,
    )


def _option_names() -> tuple[str, ...]:
    from dataclasses import fields

    return tuple(f.name for f in fields(PlannerOptions))


def _target(c: _Ctx, t: Any, key: str) -> PlanarTarget:
    c.table(t, key, TARGET_KEYS)
    try:
        if "corners" in t:
            if set(t) - {"corners"}:
                raise c.fail(key, "give either 'corners' or 'center/normal/width/height[/up]'")
            if not isinstance(t["corners"], list) or len(t["corners"]) < 3:
                raise c.fail(f"{key}.corners", "expected a list of at least 3 points [x, y, z]")
            corners = np.array(
                [c.vector(p, f"{key}.corners[{i}]", 3) for i, p in enumerate(t["corners"])]
            )
            return PlanarTarget(corners)
        for k in ("center", "normal", "width", "height"):
            if k not in t:
                raise c.fail(f"{key}.{k}", "missing key (or give 'corners')")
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
        raise c.fail(key, str(exc)) from exc


def desired_configuration(
    robot: FreeFloatingRobot, q_init: np.ndarray, theta_d: np.ndarray
) -> np.ndarray:
    """Configuration with joint angles ``theta_d`` that the reactionless motion can reach from
    ``q_init``: base attitude unchanged, centre of mass where it was (zero momentum keeps both)."""
    q = robot.configuration(theta_d, q_init[:3], q_init[3:7])
    # the centre of mass is affine in the base position for a fixed attitude: one exact step
    q[:3] += robot.center_of_mass(q_init) - robot.center_of_mass(q)
    return q
