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

from reactionless.errors import (
    FrameNotFound,
    ReactionlessError,
    ScenarioError,
    native_reason,
    native_stderr,
    one_line,
)
from reactionless.planner.constraints import Constraints
from reactionless.planner.options import PlannerOptions
from reactionless.robot import BUILTIN_VARIANTS, FreeFloatingRobot
from reactionless.servo import CameraMount, EyeInHandSystem, PinvPolicy, ReactionlessLaw
from reactionless.vision import FeatureSpec, PinholeCamera, PlanarTarget

__all__ = [
    "Scenario",
    "builtin_scenarios",
    "load_scenario",
    "scenario_from_dict",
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
    if not isinstance(name_or_path, str | Path) or not str(name_or_path):
        raise ScenarioError(f"expected a scenario name or a file path, got {name_or_path!r}")
    name_or_path = str(name_or_path)
    if name_or_path in builtin_scenarios():
        text = (resources.files("reactionless") / "scenarios" / f"{name_or_path}.toml").read_text()
        return text, f"builtin:{name_or_path}", None
    p = Path(name_or_path)
    if not p.suffix and not p.exists():
        close = difflib.get_close_matches(name_or_path, builtin_scenarios(), n=1)
        if close:
            raise ScenarioError(
                f"no scenario {name_or_path!r}: not a built-in nor a file; "
                f"did you mean {close[0]!r}?"
            )
        raise ScenarioError(
            f"no scenario {name_or_path!r}: not a built-in ({', '.join(builtin_scenarios())}) "
            "nor a file"
        )
    if p.is_dir():
        raise ScenarioError(f"{p}: cannot read scenario: is a folder, expected a .toml file")
    try:
        return p.read_bytes().decode("utf-8"), str(p), p.resolve().parent
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            f"{p}: cannot read scenario: not UTF-8 text (byte {exc.start}); expected a TOML file"
        ) from exc
    except OSError as exc:
        raise ScenarioError(
            f"{p}: cannot read scenario: {getattr(exc, 'strerror', None) or exc}"
        ) from exc


def load_scenario(name_or_path: str, features: int | None = None) -> Scenario:
    """Load and validate a scenario; ``features`` (6 or 10) overrides the file's count.

    Raises:
        ScenarioError: one line naming the file, the key and what was expected.
    """
    text, source, folder = scenario_text(name_or_path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML: {one_line(exc)}") from exc
    return scenario_from_dict(data, source, folder, features)


def scenario_from_dict(
    data: dict[str, Any],
    source: str = "<scenario>",
    folder: str | Path | None = None,
    features: int | None = None,
) -> Scenario:
    """Validate already-parsed scenario data (the TOML tables as a dict) and build the scenario.

    ``source`` names the data in messages, ``folder`` resolves a relative ``robot.urdf``.

    Raises:
        ScenarioError: one line naming the source, the key and what was expected.
    """
    if features is not None and (isinstance(features, bool) or features not in (6, 10)):
        raise ScenarioError(f"{source}: features: expected 6 or 10, got {features!r}")
    folder = Path(folder) if folder is not None else None
    try:
        # overflow in user numbers becomes inf/nan, which the checks below report
        with np.errstate(all="ignore"):
            return _build(data, source, folder, features)
    except ScenarioError:
        raise
    except ReactionlessError as exc:
        raise ScenarioError(f"{source}: {one_line(exc)}") from exc


# -- validation helpers -------------------------------------------------------------------------
REQUIRED = {
    "robot": "a table [robot] with 'builtin' or 'urdf'",
    "cameras": "one [[cameras]] table per camera",
    "initial": "a table [initial] with joint_positions",
    "desired": "a table [desired] with 'joint_positions' or 'features'",
    "name": "a string (the camera's name, prefix of its feature names)",
    "frame": "a string (the URDF link the camera is fixed to)",
    "target": "a table {center, normal, width, height} or {corners}",
    "joint_positions": "a list of joint angles [rad]",
}


class _Ctx:
    def __init__(self, where: str):
        self.where = where

    def fail(self, key: str, msg: str) -> ScenarioError:
        return ScenarioError(f"{self.where}: {key}: {msg}" if key else f"{self.where}: {msg}")

    def table(
        self, d: Any, key: str, allowed: tuple[str, ...], required: tuple[str, ...] = ()
    ) -> dict:
        if not isinstance(d, dict):
            raise self.fail(key, f"expected a table, got {_show(d)}")
        for k in d:
            if k not in allowed:
                close = difflib.get_close_matches(str(k), allowed, n=1)
                hint = (
                    f"; did you mean {close[0]!r}?"
                    if close
                    else f"; expected one of {', '.join(allowed)}"
                )
                raise self.fail(_join(key, k), f"unknown key{hint}")
        for k in required:
            if k not in d:
                what = REQUIRED.get(k)
                raise self.fail(
                    _join(key, k), f"missing key; expected {what}" if what else "missing key"
                )
        return d

    def number(self, v: Any, key: str, positive: bool = False) -> float:
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.fail(key, f"expected a number, got {_show(v)}")
        if not math.isfinite(v):
            raise self.fail(key, f"expected a finite number, got {v}")
        if positive and v <= 0:
            raise self.fail(key, f"expected a number > 0, got {v}")
        try:
            return float(v)
        except OverflowError:  # an integer beyond the float range
            raise self.fail(key, f"expected a finite number, got {v:.3e}") from None

    def integer(self, v: Any, key: str, minimum: int = 0) -> int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(key, f"expected an integer >= {minimum}, got {_show(v)}")
        if v < minimum:
            raise self.fail(key, f"expected an integer >= {minimum}, got {v}")
        return v

    def vector(self, v: Any, key: str, n: int | None = None, what: str = "") -> np.ndarray:
        if not isinstance(v, list):
            raise self.fail(
                key, f"expected a list of {n or ''}{' ' if n else ''}numbers, got {_show(v)}"
            )
        if n is not None and len(v) != n:
            raise self.fail(key, f"expected {n} numbers{what}, got {len(v)}")
        return np.array([self.number(x, f"{key}[{i}]") for i, x in enumerate(v)], dtype=float)

    def string(self, v: Any, key: str, empty: bool = False) -> str:
        if not isinstance(v, str) or (not v and not empty):
            raise self.fail(
                key, f"expected a{'' if empty else ' non-empty'} string, got {_show(v)}"
            )
        return v


def _show(v: Any) -> str:
    """A value as a message shows it: its TOML kind and, when short, the value."""
    kind = {dict: "a table", list: "a list", str: "a string", bool: "a boolean"}.get(type(v))
    if kind is None:
        kind = {int: "an integer", float: "a number"}.get(type(v), type(v).__name__)
    if isinstance(v, bool):
        return f"{kind} ({str(v).lower()})"
    if isinstance(v, str):
        shown = v if len(v) <= 40 else v[:37] + "..."
        return f"{kind} {shown!r}" if v else "an empty string"
    if isinstance(v, int | float):
        return f"{kind} ({v})" if len(str(v)) <= 40 else kind
    return kind


def _join(a: str, b: Any) -> str:
    return f"{a}.{b}" if a else str(b)


def _limits_error(
    c: _Ctx, key: str, theta: np.ndarray, robot: FreeFloatingRobot, margin: float, where: str
) -> None:
    lo, hi = robot.lower + margin, robot.upper - margin
    bad = (theta < lo) | (theta > hi)
    if not np.any(bad):
        return
    j = int(np.argmax(bad))
    if margin > 0 and robot.lower[j] <= theta[j] <= robot.upper[j]:
        raise c.fail(
            f"{key}[{j}]",
            f"{theta[j]:.6g} rad is within planner.joint_margin = {margin:g} rad of the limits "
            f"[{robot.lower[j]:.6g}, {robot.upper[j]:.6g}] of joint {robot.joint_names[j]!r} "
            f"{where}",
        )
    raise c.fail(
        f"{key}[{j}]",
        f"{theta[j]:.6g} rad outside the joint limits [{robot.lower[j]:.6g}, "
        f"{robot.upper[j]:.6g}] of joint {robot.joint_names[j]!r} {where}",
    )


def _view_error(
    c: _Ctx,
    key: str,
    index: int,
    mount: CameraMount,
    obs: Any,
    margin: float,
    where: str,
) -> None:
    """Raise when camera ``mount`` does not see its whole target (with ``margin``) in ``obs``."""
    who = f"camera {mount.name!r} (cameras[{index}])"
    if not obs.in_front:
        behind = [int(i) for i in np.flatnonzero(~(obs.depths > 0))]
        which = "target" if len(behind) == len(obs.depths) else f"target corner(s) {behind}"
        raise c.fail(key, f"{who}: {which} behind the camera {where}")
    uv = obs.corners_px
    inside = np.asarray(mount.camera.contains(uv, margin)) & np.all(np.isfinite(uv), axis=1)
    if not np.all(inside):
        i = int(np.argmin(inside))
        cam = mount.camera
        extra = f" (minus planner.image_margin = {margin:g} px)" if margin > 0 else ""
        raise c.fail(
            key,
            f"{who}: target corner {i} at ({uv[i, 0]:.1f}, {uv[i, 1]:.1f}) px outside the "
            f"{cam.width} x {cam.height} image{extra} {where}",
        )
    if not obs.visible:
        raise c.fail(key, f"{who}: target not visible (zero area or non-finite features) {where}")


def _build(data: dict, where: str, folder: Path | None, features: int | None) -> Scenario:
    c = _Ctx(where)
    c.table(data, "", TOP_KEYS, ("robot", "cameras", "initial", "desired"))
    name = c.string(data.get("name", Path(where).stem or "scenario"), "name")
    description = c.string(data.get("description", ""), "description", empty=True)
    nature = c.string(data.get("nature", ""), "nature", empty=True)

    # robot and camera frames
    rt = c.table(data["robot"], "robot", ROBOT_KEYS)
    if ("builtin" in rt) == ("urdf" in rt):
        raise c.fail(
            "robot", "give exactly one of 'builtin' (table1 | physical) or 'urdf' (a path)"
        )
    cams = data["cameras"]
    if not isinstance(cams, list) or not cams:
        raise c.fail(
            "cameras", f"expected a non-empty array of tables [[cameras]], got {_show(cams)}"
        )
    frames = []
    for i, cam in enumerate(cams):
        c.table(cam, f"cameras[{i}]", CAMERA_KEYS, ("name", "frame", "target"))
        frames.append(c.string(cam["frame"], f"cameras[{i}].frame"))
    robot, robot_label = _robot(c, rt, frames, folder)

    # features
    ft = c.table(data.get("features", {}), "features", FEATURE_KEYS)
    if features is None:
        count = ft.get("count", 6)
        if isinstance(count, bool) or not isinstance(count, int) or count not in (6, 10):
            raise c.fail("features.count", f"expected 6 or 10, got {_show(count)}")
    else:
        count = features
    per_cam, rem = divmod(int(count), len(cams))
    if rem or per_cam not in (3, 5):
        raise c.fail(
            "features.count",
            f"{count} features do not split into 3 or 5 per camera over {len(cams)} camera(s)",
        )
    corner = c.integer(ft.get("corner", 0), "features.corner", 0)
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
        target = _target(c, cam["target"], f"{key}.target")
        if spec.corner is not None and spec.corner >= target.n_corners:
            raise c.fail(
                "features.corner",
                f"expected an index below {target.n_corners} ({key}.target has "
                f"{target.n_corners} corners), got {spec.corner}",
            )
        mounts.append(CameraMount(cname, frames[i], camera, target))
    names = [m.name for m in mounts]
    if len(set(names)) != len(names):
        raise c.fail("cameras", f"camera names must be unique, got {names}")

    # law and options
    lt = c.table(data.get("law", {}), "law", LAW_KEYS)
    try:
        law = ReactionlessLaw(PinvPolicy(**{k: c.number(v, f"law.{k}") for k, v in lt.items()}))
    except ScenarioError:
        raise
    except ReactionlessError as exc:
        raise c.fail("law", one_line(exc)) from exc
    options = _options(c, data.get("planner", {}))

    # initial configuration
    n = robot.n_joints
    of_robot = f" (one per joint of {robot_label}, which has {n})"
    it = c.table(data["initial"], "initial", INITIAL_KEYS, ("joint_positions",))
    theta0 = c.vector(it["joint_positions"], "initial.joint_positions", n, of_robot)
    p0 = c.vector(it.get("base_position", [0.0, 0.0, 0.0]), "initial.base_position", 3)
    quat0 = c.vector(it.get("base_quaternion", [0.0, 0.0, 0.0, 1.0]), "initial.base_quaternion", 4)
    qn = float(np.linalg.norm(quat0))
    if not (math.isfinite(qn) and qn >= 1e-9):
        raise c.fail(
            "initial.base_quaternion",
            f"expected a non-zero quaternion [x, y, z, w], got norm {qn:.3g}",
        )
    _limits_error(c, "initial.joint_positions", theta0, robot, options.joint_margin, "at the start")
    try:
        q_init = robot.configuration(theta0, p0, quat0)
    except ReactionlessError as exc:
        raise c.fail("initial", one_line(exc)) from exc

    mounts_t = tuple(mounts)
    system = EyeInHandSystem(robot, mounts_t, spec, law)

    # the start must be valid: each target fully in view, above the singularity bound
    st = _evaluate(c, system, q_init, "initial", "at the start")
    for i, (m, o) in enumerate(zip(mounts_t, st.observations, strict=True)):
        _view_error(c, "initial", i, m, o, options.image_margin, "at the start")
    if not (np.isfinite(st.mu) and np.all(np.isfinite(st.features))):
        raise c.fail("initial", "numerical breakdown at the start (non-finite features or mu)")
    if st.mu < options.mu_min:
        raise c.fail(
            "initial",
            f"singularity index mu = {st.mu:.4g} below planner.mu_min = "
            f"{options.mu_min:.4g} at the start",
        )
    if not st.law.regular:
        raise c.fail(
            "initial",
            f"the reactionless law is singular at the start (rank of J1 {st.law.primary_rank} "
            f"of {system.m}, of the reactionless task {st.law.secondary_rank} of 3)",
        )
    cause = Constraints(system, options).check(st)
    if cause:  # the planner's own test, should a check above ever miss a case
        raise c.fail("initial", f"{cause.replace('_', ' ')} constraint violated at the start")

    # desired image
    dt_ = c.table(data["desired"], "desired", DESIRED_KEYS)
    if ("joint_positions" in dt_) == ("features" in dt_):
        raise c.fail("desired", "give exactly one of 'joint_positions' or 'features'")
    desired_theta = None
    if "joint_positions" in dt_:
        key = "desired.joint_positions"
        desired_theta = c.vector(dt_["joint_positions"], key, n, of_robot)
        _limits_error(c, key, desired_theta, robot, 0.0, "at the desired configuration")
        try:
            q_d = desired_configuration(robot, q_init, desired_theta)
        except ReactionlessError as exc:
            raise c.fail(key, one_line(exc)) from exc
        obs = system.observe(robot.camera_poses(q_d))
        for i, (m, o) in enumerate(zip(mounts_t, obs, strict=True)):
            _view_error(c, key, i, m, o, 0.0, "at the desired configuration")
        s_d = system.features(q_d)
    else:
        fnames = ", ".join(system.feature_names)
        s_d = c.vector(
            dt_["features"], "desired.features", system.m, f" for {system.m} features ({fnames})"
        )
        per = system.per_camera
        for i, (m, sl) in enumerate(zip(mounts_t, system.camera_slices(), strict=True)):
            xg, yg, a = s_d[sl][:3]
            cam = m.camera
            who = f"camera {m.name!r} (cameras[{i}])"
            if not cam.contains(np.array([[xg, yg]]))[0]:
                raise c.fail(
                    f"desired.features[{i * per}:{i * per + 2}]",
                    f"{who}: centroid ({xg:g}, {yg:g}) px outside the {cam.width} x {cam.height} "
                    "image",
                )
            if not a > 0:
                raise c.fail(
                    f"desired.features[{i * per + 2}]",
                    f"{who}: expected an area > 0 px^2, got {a:g}",
                )
            if a > cam.width * cam.height:
                raise c.fail(
                    f"desired.features[{i * per + 2}]",
                    f"{who}: area {a:g} px^2 larger than the {cam.width} x {cam.height} image",
                )
            if per == 5:
                x, y = s_d[sl][3:5]
                if not cam.contains(np.array([[x, y]]))[0]:
                    raise c.fail(
                        f"desired.features[{i * per + 3}:{i * per + 5}]",
                        f"{who}: corner {spec.corner} at ({x:g}, {y:g}) px outside the "
                        f"{cam.width} x {cam.height} image",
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


def _robot(
    c: _Ctx, rt: dict, frames: list[str], folder: Path | None
) -> tuple[FreeFloatingRobot, str]:
    """The robot of ``[robot]`` with the cameras' frames, and how messages name it (errors name
    the key at fault)."""
    try:
        if "builtin" in rt:
            variant = c.string(rt["builtin"], "robot.builtin")
            if variant not in BUILTIN_VARIANTS:
                close = difflib.get_close_matches(variant, BUILTIN_VARIANTS, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise c.fail(
                    "robot.builtin",
                    f"expected one of {', '.join(BUILTIN_VARIANTS)}, got {variant!r}{hint}",
                )
            robot = FreeFloatingRobot.builtin(variant)
            if tuple(frames) != robot.camera_frames:
                robot = FreeFloatingRobot(robot.urdf, frames, name=robot.name)
            return robot, f"the built-in robot {variant!r}"
        written = c.string(rt["urdf"], "robot.urdf")
        upath = Path(written)
        if not upath.is_absolute() and folder is not None:
            upath = folder / upath
        shown = repr(written) + (" (relative to the scenario file)" if folder else "")
        if upath.is_dir():
            raise c.fail("robot.urdf", f"cannot read URDF {shown}: is a folder")
        try:
            text = upath.read_bytes().decode("utf-8")
        except UnicodeDecodeError:
            raise c.fail("robot.urdf", f"cannot read URDF {shown}: not UTF-8 text") from None
        except OSError as exc:
            raise c.fail(
                "robot.urdf", f"cannot read URDF {shown}: {exc.strerror or one_line(exc)}"
            ) from None
        return _parse_urdf(c, text, frames, written, upath.stem), f"the URDF {written!r}"
    except FrameNotFound as exc:
        i = frames.index(exc.name) if exc.name in frames else 0
        raise c.fail(f"cameras[{i}].frame", one_line(exc)) from exc
    except ScenarioError:
        raise
    except ReactionlessError as exc:
        raise c.fail("robot", one_line(exc)) from exc


def _parse_urdf(
    c: _Ctx, text: str, frames: list[str], written: str, name: str
) -> FreeFloatingRobot:
    """Build the robot from URDF text; the parser's own reason goes into the one-line message."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise c.fail("robot.urdf", f"{written!r}: cannot parse URDF: not XML ({exc})") from None
    if root.tag != "robot":
        raise c.fail(
            "robot.urdf",
            f"{written!r}: cannot parse URDF: the root element is <{root.tag}>, expected <robot>",
        )
    try:
        with native_stderr() as native:
            return FreeFloatingRobot(text, frames, name=name)
    except FrameNotFound:
        raise
    except ReactionlessError as exc:
        reason = native_reason(native)
        msg = f"cannot parse URDF: {reason}" if reason else one_line(exc)
        raise c.fail("robot.urdf", f"{written!r}: {msg}") from exc


def _evaluate(c: _Ctx, system: EyeInHandSystem, q: np.ndarray, key: str, where: str) -> Any:
    try:
        return system.evaluate(q)
    except ReactionlessError as exc:
        raise c.fail(key, f"cannot evaluate the robot {where}: {one_line(exc)}") from exc
    except np.linalg.LinAlgError as exc:
        raise c.fail(
            key,
            f"the robot's mass matrix is singular {where} (a link without mass or inertia?)",
        ) from exc


def _option_names() -> tuple[str, ...]:
    from dataclasses import fields

    return tuple(f.name for f in fields(PlannerOptions))


def _options(c: _Ctx, table: Any) -> PlannerOptions:
    """``[planner]`` over the defaults; each bad option is reported under its own key."""
    pt = c.table(table, "planner", _option_names())
    for k, v in pt.items():
        key = f"planner.{k}"
        if isinstance(v, float) and not math.isfinite(v) and not (k == "time_limit" and v > 0):
            raise c.fail(key, f"expected a finite number, got {v}")
        try:
            PlannerOptions.from_dict({k: v})
        except ReactionlessError as exc:
            msg = one_line(exc)
            if msg.startswith(f"planner option {k}"):
                msg = msg.rsplit(": ", 1)[-1]
            raise c.fail(key, f"{msg}, got {_show(v)}") from exc
        except (TypeError, ValueError, OverflowError) as exc:
            raise c.fail(key, f"invalid value {_show(v)}") from exc
    try:
        return PlannerOptions.from_dict(dict(pt))
    except ReactionlessError as exc:
        raise c.fail("planner", one_line(exc)) from exc


def _target(c: _Ctx, t: Any, key: str) -> PlanarTarget:
    c.table(t, key, TARGET_KEYS)
    try:
        if "corners" in t:
            if set(t) - {"corners"}:
                raise c.fail(key, "give either 'corners' or 'center/normal/width/height[/up]'")
            if not isinstance(t["corners"], list) or len(t["corners"]) < 3:
                raise c.fail(
                    f"{key}.corners",
                    f"expected a list of at least 3 points [x, y, z], got {_show(t['corners'])}"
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


def desired_configuration(
    robot: FreeFloatingRobot, q_init: np.ndarray, theta_d: np.ndarray
) -> np.ndarray:
    """Configuration with joint angles ``theta_d`` that the reactionless motion can reach from
    ``q_init``: base attitude unchanged, centre of mass where it was (zero momentum keeps both)."""
    q = robot.configuration(theta_d, q_init[:3], q_init[3:7])
    # the centre of mass is affine in the base position for a fixed attitude: one exact step
    q[:3] += robot.center_of_mass(q_init) - robot.center_of_mass(q)
    return q
