"""Robot builder: a satellite bus, N arm URDFs, a camera on each end effector (docs/robots.md).

A robot SPEC (TOML) names the bus and the arms::

    name = "panda-pair"
    [base]
    mass = 500.0                  # [kg]
    size = [1.2, 1.2, 1.2]        # box [m], centred on the base origin (visual and collision)
    # inertia = [ixx, iyy, izz(, ixy, ixz, iyz)]  [kg m^2] at the centre of mass; default: the
    # solid box of that mass and size; com = [x, y, z] [m] (default the origin)
    [[arms]]
    urdf = "package://example-robot-data/robots/panda_description/urdf/panda.urdf"
    end_effector = "panda_link8"  # the link that carries the camera
    xyz = [0.6, 0.3, 0.0]         # mount: arm root in the base frame [m] ...
    rpy = [0.0, 1.5708, 0.0]      # ... and its orientation (roll, pitch, yaw) [rad]
    prefix = "left_"              # default "arm1_", "arm2_", ...: names stay unique
    camera = { name = "left_camera", xyz = [0.0, 0.0, 0.05], rpy = [0.0, 0.0, 0.0] }

The camera frame follows the scenario convention: z the optical axis, x image right, y image down.
:func:`build_robot` returns the URDF text (meshes as absolute paths, see
:mod:`reactionless.robot.arm_import`), the camera frame names and notes on what was changed.
The bus and each camera get ``<collision>`` boxes; the arms keep their own collision geometry.
"""

from __future__ import annotations

import math
import tomllib
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from reactionless.errors import ModelError, one_line
from reactionless.robot.arm_import import import_arm, package_dirs, resolve_url

__all__ = ["BuiltRobot", "build_robot", "load_robot_spec", "CAMERA_BOX"]

SPEC_KEYS = ("name", "base", "arms", "packages")
BASE_KEYS = ("link", "mass", "size", "inertia", "com")
ARM_KEYS = ("urdf", "end_effector", "xyz", "rpy", "prefix", "camera")
CAMERA_KEYS = ("name", "xyz", "rpy", "mass")
#: Size of each camera's box [m] (visual and collision), centred on the camera frame.
CAMERA_BOX = (0.06, 0.06, 0.04)


@dataclass(frozen=True)
class BuiltRobot:
    """A composed robot: ``urdf`` text, ``camera_frames`` (arm order), the movable joints of
    each arm (``arm_chains``, prefixed names), the masses it was given [kg] and ``notes``."""

    name: str
    urdf: str
    camera_frames: tuple[str, ...]
    arm_chains: tuple[tuple[str, ...], ...]
    base_mass: float
    base_inertia: np.ndarray
    notes: tuple[str, ...]


class _Spec:
    """One-line errors naming the SPEC and the key."""

    def __init__(self, where: str):
        self.where = where

    def fail(self, key: str, msg: str) -> ModelError:
        return ModelError(f"{self.where}: {key}: {msg}" if key else f"{self.where}: {msg}")

    def table(self, d: Any, key: str, allowed: tuple[str, ...], required=()) -> dict:
        if not isinstance(d, dict):
            raise self.fail(key, "expected a table")
        for k in d:
            if k not in allowed:
                where = f"{key}.{k}" if key else k
                raise self.fail(where, f"unknown key; expected one of {', '.join(allowed)}")
        for k in required:
            if k not in d:
                raise self.fail(f"{key}.{k}" if key else k, "missing key")
        return d

    def numbers(self, v: Any, key: str, sizes: tuple[int, ...]) -> np.ndarray:
        ok = isinstance(v, list) and len(v) in sizes
        ok = ok and all(isinstance(x, int | float) and not isinstance(x, bool) for x in v)
        if not ok or not all(math.isfinite(x) for x in v):
            n = " or ".join(map(str, sizes))
            raise self.fail(key, f"expected a list of {n} finite numbers, got {v!r}")
        return np.array(v, dtype=float)

    def positive(self, v: Any, key: str, zero_ok: bool = False) -> float:
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise self.fail(key, f"expected a finite number, got {v!r}")
        if v < 0 or (v == 0 and not zero_ok):
            raise self.fail(key, f"expected a number {'>=' if zero_ok else '>'} 0, got {v}")
        return float(v)

    def name(self, v: Any, key: str) -> str:
        if not isinstance(v, str) or not v or any(ch.isspace() for ch in v):
            raise self.fail(key, f"expected a name without spaces, got {v!r}")
        return v


def load_robot_spec(path: str | Path) -> BuiltRobot:
    """Build the robot of the SPEC file at ``path`` (relative arm paths from its folder)."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ModelError(f"cannot read robot spec {str(p)!r}: {exc.strerror or exc}") from exc
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ModelError(f"{p}: not a valid TOML robot spec: {one_line(exc)}") from exc
    return build_robot(data, p.resolve().parent, str(p))


def build_robot(spec: dict, folder: Path | None = None, where: str = "<spec>") -> BuiltRobot:
    """Compose the robot of ``spec`` (parsed TOML; module docstring). ``folder`` resolves
    relative paths; ``where`` names the SPEC in messages. Raises :class:`ModelError`."""
    s = _Spec(where)
    folder = folder or Path.cwd()
    s.table(spec, "", SPEC_KEYS, ("base", "arms"))
    name = s.name(spec.get("name", Path(where).stem or "robot"), "name")
    pk = s.table(spec.get("packages", {}), "packages", tuple(spec.get("packages", {})))
    packages = package_dirs({k: folder / str(v) for k, v in pk.items()})
    base_link, mass, inertia, com, size = _base(s, spec["base"])
    robot = ET.Element("robot", name=name)
    robot.append(_base_link(base_link, mass, inertia, com, size))
    arms = spec["arms"]
    if not isinstance(arms, list) or not arms:
        raise s.fail("arms", "expected one [[arms]] table per arm")
    cameras: list[str] = []
    chains: list[tuple[str, ...]] = []
    notes: list[str] = []
    names: set[tuple[str, str]] = {("link", base_link)}
    for k, arm in enumerate(arms):
        key = f"arms[{k}]"
        s.table(arm, key, ARM_KEYS, ("urdf", "end_effector", "camera"))
        url = arm["urdf"]
        if not isinstance(url, str) or not url:
            raise s.fail(f"{key}.urdf", f"expected a path or package:// URL, got {url!r}")
        try:
            path = resolve_url(url, folder, packages)
        except ModelError as exc:
            raise s.fail(f"{key}.urdf", f"cannot read arm URDF: {one_line(exc)}") from exc
        prefix = arm.get("prefix", f"arm{k + 1}_")
        if not isinstance(prefix, str):
            raise s.fail(f"{key}.prefix", f"expected a string, got {prefix!r}")
        tip = s.name(arm["end_effector"], f"{key}.end_effector")
        try:
            imported = import_arm(path, prefix, tip, packages)
        except ModelError as exc:
            raise s.fail(key, one_line(exc)) from exc
        for e in imported.elements:
            ename = str(e.get("name"))
            if e.tag != "material" and (e.tag, ename) in names:
                raise s.fail(f"{key}.prefix", f"{e.tag} {ename!r} exists already; give a prefix")
            names.add((e.tag, ename))
            robot.append(e)
        xyz = s.numbers(arm.get("xyz", [0.0, 0.0, 0.0]), f"{key}.xyz", (3,))
        rpy = s.numbers(arm.get("rpy", [0.0, 0.0, 0.0]), f"{key}.rpy", (3,))
        robot.append(_fixed(f"{prefix}mount", base_link, imported.root, xyz, rpy))
        cam = s.table(arm["camera"], f"{key}.camera", CAMERA_KEYS, ("name",))
        cname = s.name(cam["name"], f"{key}.camera.name")
        if ("link", cname) in names or cname in cameras:
            raise s.fail(f"{key}.camera.name", f"{cname!r} is already a link or camera name")
        cxyz = s.numbers(cam.get("xyz", [0.0, 0.0, 0.0]), f"{key}.camera.xyz", (3,))
        crpy = s.numbers(cam.get("rpy", [0.0, 0.0, 0.0]), f"{key}.camera.rpy", (3,))
        cmass = s.positive(cam.get("mass", 0.0), f"{key}.camera.mass", zero_ok=True)
        robot.append(_camera_link(cname, cmass))
        robot.append(_fixed(f"{cname}_joint", imported.tip, cname, cxyz, crpy))
        names.add(("link", cname))
        cameras.append(cname)
        chains.append(tuple(imported.chain))
        notes += [f"arm {k + 1} ({path.name}): {n}" for n in imported.notes]
        if not imported.chain:
            raise s.fail(
                f"{key}.end_effector", f"no movable joint between the arm's root and {tip!r}"
            )
    ET.indent(robot)
    text = '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"
    return BuiltRobot(name, text, tuple(cameras), tuple(chains), mass, inertia, tuple(notes))


def _base(s: _Spec, table: Any) -> tuple[str, float, np.ndarray, np.ndarray, np.ndarray]:
    b = s.table(table, "base", BASE_KEYS, ("mass", "size"))
    link = s.name(b.get("link", "base"), "base.link")
    mass = s.positive(b["mass"], "base.mass")
    size = s.numbers(b["size"], "base.size", (3,))
    if not np.all(size > 0):
        raise s.fail("base.size", f"expected three sides > 0 [m], got {b['size']}")
    com = s.numbers(b.get("com", [0.0, 0.0, 0.0]), "base.com", (3,))
    if "inertia" in b:
        v = s.numbers(b["inertia"], "base.inertia", (3, 6))
        I = np.diag(v[:3])
        if len(v) == 6:
            I[0, 1] = I[1, 0] = v[3]
            I[0, 2] = I[2, 0] = v[4]
            I[1, 2] = I[2, 1] = v[5]
        lam = np.linalg.eigvalsh(I)
        if not (lam[0] > 0 and lam[0] + lam[1] >= lam[2] * (1 - 1e-9)):
            raise s.fail(
                "base.inertia",
                "not the inertia of a rigid body (positive definite, principal moments "
                f"I1 + I2 >= I3), eigenvalues {', '.join(f'{x:.4g}' for x in lam)}",
            )
    else:
        x, y, z = size
        I = mass / 12.0 * np.diag([y * y + z * z, x * x + z * z, x * x + y * y])
    return link, mass, I, com, size


def _xyz_rpy(parent: ET.Element, xyz, rpy) -> None:
    ET.SubElement(
        parent,
        "origin",
        xyz=" ".join(repr(float(v)) for v in xyz),
        rpy=" ".join(repr(float(v)) for v in rpy),
    )


def _box(link: ET.Element, size) -> None:
    for tag in ("visual", "collision"):
        el = ET.SubElement(link, tag)
        _xyz_rpy(el, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        g = ET.SubElement(el, "geometry")
        ET.SubElement(g, "box", size=" ".join(repr(float(v)) for v in size))


def _base_link(name: str, mass: float, I: np.ndarray, com, size) -> ET.Element:
    link = ET.Element("link", name=name)
    inertial = ET.SubElement(link, "inertial")
    _xyz_rpy(inertial, com, (0.0, 0.0, 0.0))
    ET.SubElement(inertial, "mass", value=repr(mass))
    ET.SubElement(
        inertial,
        "inertia",
        ixx=repr(float(I[0, 0])),
        iyy=repr(float(I[1, 1])),
        izz=repr(float(I[2, 2])),
        ixy=repr(float(I[0, 1])),
        ixz=repr(float(I[0, 2])),
        iyz=repr(float(I[1, 2])),
    )
    _box(link, size)
    return link


def _camera_link(name: str, mass: float) -> ET.Element:
    link = ET.Element("link", name=name)
    if mass > 0:  # a small solid box
        x, y, z = CAMERA_BOX
        inertial = ET.SubElement(link, "inertial")
        _xyz_rpy(inertial, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        ET.SubElement(inertial, "mass", value=repr(mass))
        k = mass / 12.0
        ET.SubElement(
            inertial,
            "inertia",
            ixx=repr(k * (y * y + z * z)),
            iyy=repr(k * (x * x + z * z)),
            izz=repr(k * (x * x + y * y)),
            ixy="0",
            ixz="0",
            iyz="0",
        )
    _box(link, CAMERA_BOX)
    return link


def _fixed(name: str, parent: str, child: str, xyz, rpy) -> ET.Element:
    j = ET.Element("joint", name=name, type="fixed")
    _xyz_rpy(j, xyz, rpy)
    ET.SubElement(j, "parent", link=parent)
    ET.SubElement(j, "child", link=child)
    return j
