"""The ``[robot]`` section: a built-in variant, a URDF file or a robot SPEC, with the cameras'
frames."""

from __future__ import annotations

import difflib
from pathlib import Path

from reactionless.errors import (
    FrameNotFound,
    ReactionlessError,
    ScenarioError,
    native_reason,
    native_stderr,
    one_line,
)
from reactionless.robot import BUILTIN_VARIANTS, FreeFloatingRobot
from reactionless.robot.builder import load_robot_spec
from reactionless.scenario.fields import ROBOT_KEYS, Fields


def robot_section(
    c: Fields, table: object, frames: list[str], folder: Path | None
) -> tuple[FreeFloatingRobot, str]:
    """The robot of ``[robot]`` with the cameras' ``frames`` (camera order), and how messages
    name it. ``folder`` resolves a relative ``urdf`` path; errors name the key at fault."""
    rt = c.table(table, "robot", ROBOT_KEYS)
    if sum(k in rt for k in ROBOT_KEYS) != 1:
        raise c.fail(
            "robot",
            "give exactly one of 'builtin' (table1 | physical), 'urdf' (a path) or 'spec' "
            "(a robot SPEC for reactionless robot build)",
        )
    try:
        if "builtin" in rt:
            return _builtin(c, rt["builtin"], frames)
        if "spec" in rt:
            return _spec(c, rt["spec"], frames, folder)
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


def _spec(
    c: Fields, value: object, frames: list[str], folder: Path | None
) -> tuple[FreeFloatingRobot, str]:
    """The robot a SPEC builds (:mod:`reactionless.robot.builder`), at load time, so that its
    arm meshes stay where their package is installed."""
    written = c.string(value, "robot.spec")
    path = Path(written)
    if not path.is_absolute() and folder is not None:
        path = folder / path
    if not path.is_file():
        where = " (relative to the scenario file)" if folder else ""
        raise c.fail("robot.spec", f"no robot SPEC file {written!r}{where}")
    try:
        built = load_robot_spec(path)
    except ReactionlessError as exc:
        raise c.fail("robot.spec", one_line(exc)) from exc
    return FreeFloatingRobot(built.urdf, frames, name=built.name), f"the robot SPEC {written!r}"


def _builtin(c: Fields, value: object, frames: list[str]) -> tuple[FreeFloatingRobot, str]:
    variant = c.string(value, "robot.builtin")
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


def _parse_urdf(
    c: Fields, text: str, frames: list[str], written: str, name: str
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
