"""One arm URDF made ready to mount on a bus (used by :mod:`reactionless.robot.builder`).

- every link, joint and material name gets the arm's prefix (two copies of one arm can coexist);
- ``package://PKG/...`` and relative mesh paths become absolute paths (Pinocchio, coal and
  MuJoCo load them; see :func:`package_dirs` for where packages are looked up);
- meshes MuJoCo and the animation cannot read (COLLADA ``.dae``, anything but STL and OBJ): a
  visual is replaced by its link's STL/OBJ collision mesh when there is one, else dropped; such
  a collision element is dropped; each case is reported in the notes;
- movable joints off the chain from the arm's root to its end effector (grippers, fingers,
  mimic joints) become fixed joints at their zero position (clamped into their limits);
- elements other than links, joints and materials (``transmission``, ``gazebo``) are dropped.
"""

from __future__ import annotations

import copy
import os
import xml.etree.ElementTree as ET
from collections import Counter
from importlib import metadata
from pathlib import Path

import numpy as np
import pinocchio as pin

from reactionless.errors import ModelError

__all__ = ["ImportedArm", "import_arm", "package_dirs", "resolve_url", "MESH_SUFFIXES"]

#: Mesh formats every consumer reads (Pinocchio/coal, MuJoCo, the animation).
MESH_SUFFIXES = (".stl", ".obj")
MOVABLE = ("revolute", "continuous", "prismatic")
_EXTRA = "pip install 'reactionless[robots]'"


def package_dirs(extra: dict[str, Path] | None = None) -> dict[str, list[Path]]:
    """Folders that may hold ROS package ``name``: the ``extra`` ones (a SPEC's ``[packages]``),
    ``ROS_PACKAGE_PATH`` entries named like the package, and the installed
    ``example-robot-data`` distribution (its ``share/example-robot-data``)."""
    out: dict[str, list[Path]] = {k: [Path(v)] for k, v in (extra or {}).items()}
    for entry in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
        if entry:
            p = Path(entry)
            out.setdefault(p.name, []).append(p)
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        return out
    share = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data")))
    if share.is_dir():
        out.setdefault("example-robot-data", []).append(share)
    return out


def resolve_url(url: str, base: Path, packages: dict[str, list[Path]]) -> Path:
    """Absolute path of ``package://PKG/rel``, ``file://path``, an absolute or a ``base``-relative
    path. Raises :class:`ModelError` (one line) when the package or the file is missing."""
    if url.startswith("package://"):
        name, _, rel = url[len("package://") :].partition("/")
        roots = packages.get(name, [])
        # the URDF may sit inside the package: an ancestor folder of that name
        roots = roots + [p for p in base.resolve().parents if p.name == name]
        if not roots:
            hint = f"; {_EXTRA}" if name == "example-robot-data" else ""
            raise ModelError(
                f"package {name!r} of {url!r} not found (give it under [packages], or in "
                f"ROS_PACKAGE_PATH){hint}"
            )
        for r in roots:
            if (r / rel).exists():
                return (r / rel).resolve()
        raise ModelError(f"{url!r}: no file {rel!r} in package {name!r} ({roots[0]})")
    path = Path(url[len("file://") :] if url.startswith("file://") else url)
    if not (path if path.is_absolute() else base / path).exists():
        where = "" if path.is_absolute() else " (relative to the file that names it)"
        raise ModelError(f"file {url!r} not found{where}")
    path = path if path.is_absolute() else base / path
    return path.resolve()


class ImportedArm:
    """The elements of one arm, renamed and resolved.

    Attributes:
        root: the prefixed name of the arm's root link (the one no joint is the child of).
        tip: the prefixed end-effector link.
        elements: the ``<material>``, ``<link>`` and ``<joint>`` elements to add to the robot.
        chain: prefixed names of the movable joints from the root to the tip.
        notes: what was changed (fixed joints, replaced or dropped meshes, dropped elements).
    """

    def __init__(self, root: str, tip: str, elements, chain, notes):
        self.root, self.tip = root, tip
        self.elements: list[ET.Element] = elements
        self.chain: list[str] = chain
        self.notes: list[str] = notes


def import_arm(
    path: Path, prefix: str, end_effector: str, packages: dict[str, list[Path]]
) -> ImportedArm:
    """Read the arm URDF at ``path`` and prepare it (module docstring). ``end_effector`` is the
    (unprefixed) link that will carry the camera."""
    try:
        root = ET.fromstring(path.read_bytes())
    except OSError as exc:
        raise ModelError(f"cannot read arm URDF {str(path)!r}: {exc.strerror or exc}") from exc
    except ET.ParseError as exc:
        raise ModelError(f"arm URDF {str(path)!r} is not XML ({exc})") from exc
    if root.tag != "robot":
        raise ModelError(f"arm URDF {str(path)!r}: the root element is <{root.tag}>, not <robot>")
    links = {str(e.get("name")): e for e in root.findall("link")}
    joints = root.findall("joint")
    parent_of = {_ref(j, "child"): j for j in joints}
    roots = [n for n in links if n not in parent_of]
    if len(roots) != 1:
        raise ModelError(f"arm URDF {str(path)!r}: expected one root link, found {roots}")
    if end_effector not in links:
        raise ModelError(f"no link {end_effector!r} in {path.name}; its links are {list(links)}")
    chain_joints, link = [], end_effector
    while link in parent_of:
        j = parent_of[link]
        chain_joints.append(j)
        link = _ref(j, "parent")
    on_chain = {id(j) for j in chain_joints}
    notes: list[str] = []
    names = {str(j.get("name")) for j in joints} | set(links)
    chain = []
    for j in joints:
        kind = j.get("type")
        if kind not in MOVABLE:
            continue
        if id(j) in on_chain:
            if j.find("mimic") is not None:
                raise ModelError(f"{path.name}: mimic joint {j.get('name')!r} on the arm's chain")
            chain.append(prefix + str(j.get("name")))
        else:
            notes.append(_fix(j, end_effector))
    materials = {str(m.get("name")) for m in root.findall("material")}
    kept = [e for e in root if e.tag in ("link", "joint", "material")]
    dropped = Counter(str(e.tag) for e in root if e.tag not in ("link", "joint", "material"))
    notes += [f"dropped {n} <{tag}> element(s)" for tag, n in sorted(dropped.items())]
    for e in kept:
        if e.get("name") in names or e.tag == "material":
            e.set("name", prefix + str(e.get("name")))
        for sub in e.iter():
            if sub.tag in ("parent", "child") and sub.get("link") in links:
                sub.set("link", prefix + str(sub.get("link")))
            elif sub.tag == "mimic" and sub.get("joint"):
                sub.set("joint", prefix + str(sub.get("joint")))
            elif sub.tag == "material" and sub is not e and sub.get("name") in materials:
                sub.set("name", prefix + str(sub.get("name")))
        if e.tag == "link":
            notes += _meshes(e, path.parent, packages)
    return ImportedArm(prefix + roots[0], prefix + end_effector, kept, chain, notes)


def _ref(joint: ET.Element, tag: str) -> str:
    """The link a joint's ``<parent>`` or ``<child>`` names."""
    el = joint.find(tag)
    if el is None or not el.get("link"):
        raise ModelError(f"joint {joint.get('name')!r} has no <{tag} link=...>")
    return str(el.get("link"))


def _fix(joint: ET.Element, tip: str) -> str:
    """Turn a movable joint into a fixed one at its zero position clamped into its limits."""
    limit = joint.find("limit")
    lo = float(limit.get("lower", "0")) if limit is not None else 0.0
    hi = float(limit.get("upper", "0")) if limit is not None else 0.0
    kind = joint.get("type")
    x = 0.0 if kind == "continuous" else min(max(0.0, lo), hi)
    if x != 0.0:
        axis_el = joint.find("axis")
        xyz = axis_el.get("xyz", "1 0 0") if axis_el is not None else "1 0 0"
        axis = np.array([float(v) for v in xyz.split()])
        axis = axis / np.linalg.norm(axis)
        o = joint.find("origin")
        if o is None:
            o = ET.SubElement(joint, "origin")
        M = pin.SE3(
            pin.rpy.rpyToMatrix(*[float(v) for v in o.get("rpy", "0 0 0").split()]),
            np.array([float(v) for v in o.get("xyz", "0 0 0").split()]),
        )
        if kind == "prismatic":
            M = M * pin.SE3(np.eye(3), axis * x)
        else:
            M = M * pin.SE3(pin.AngleAxis(x, axis).matrix(), np.zeros(3))
        o.set("xyz", " ".join(repr(float(v)) for v in M.translation))
        o.set("rpy", " ".join(repr(float(v)) for v in pin.rpy.matrixToRpy(M.rotation)))
    for sub in list(joint):
        if sub.tag in ("mimic", "limit", "axis", "dynamics", "safety_controller", "calibration"):
            joint.remove(sub)
    joint.set("type", "fixed")
    unit = "m" if kind == "prismatic" else "rad"
    name = joint.get("name")
    return f"fixed joint {name!r} ({kind}) at {x:g} {unit}: not on the chain to {tip!r}"


def _meshes(link: ET.Element, base: Path, packages: dict[str, list[Path]]) -> list[str]:
    """Resolve the link's mesh paths; replace or drop meshes of formats not everyone reads."""
    notes = []
    readable, mesh_file = None, ""
    for col in link.findall("collision"):
        mesh = col.find("geometry/mesh")
        if mesh is None:
            continue
        path = resolve_url(str(mesh.get("filename", "")), base, packages)
        if path.suffix.lower() in MESH_SUFFIXES:
            mesh.set("filename", str(path))
            if readable is None:
                readable, mesh_file = col, str(path)
        else:
            link.remove(col)
            notes.append(f"dropped collision mesh {path.name} of link {link.get('name')!r}")
    for vis in link.findall("visual"):
        mesh = vis.find("geometry/mesh")
        if mesh is None:
            continue
        path = resolve_url(str(mesh.get("filename", "")), base, packages)
        if path.suffix.lower() in MESH_SUFFIXES:
            mesh.set("filename", str(path))
            continue
        link.remove(vis)
        if readable is None:
            notes.append(f"dropped visual mesh {path.name} of link {link.get('name')!r}")
            continue
        new = ET.SubElement(link, "visual")
        for sub in readable:
            new.append(copy.deepcopy(sub))  # the collision's origin and geometry
        mat = vis.find("material")
        if mat is not None:
            new.append(mat)
        shown = Path(mesh_file).name
        notes.append(f"visual {path.name} of link {link.get('name')!r} shown by {shown}")
    return notes
