"""URDF text as the robot model reads it: ``continuous`` joints become unbounded revolute joints.

Pinocchio models a URDF ``continuous`` joint with ``(cos, sin)`` (``nq = 2``, ``nv = 1``), which
forgets how many turns the joint has made. The library keeps joint angles unwrapped instead: every
continuous joint is read as a ``revolute`` joint about the same axis with no position limits, so
that ``q`` keeps one number per joint [rad] (``nq = 7 + n``), an angle may pass ``+-pi`` and grow
without bound, and ``pin.integrate`` / ``pin.difference`` are plain sums on it. The kinematics and
dynamics are those of the continuous joint at ``(cos theta, sin theta)`` (tested against
Pinocchio's own model of it). :class:`~reactionless.robot.FreeFloatingRobot` is the one place that
applies this mapping; plan files store the unwrapped angles.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from reactionless.errors import ModelError

__all__ = ["as_revolute", "UNBOUNDED"]

#: Placeholder limit [rad] written for a continuous joint; the model replaces it by +-inf.
UNBOUNDED = 1e300


def as_revolute(urdf_text: str) -> tuple[str, tuple[str, ...]]:
    """``(text, names)``: the URDF with each ``continuous`` joint rewritten as a ``revolute``
    joint with placeholder limits ``+-UNBOUNDED`` (its ``effort`` and ``velocity`` kept; a
    missing ``velocity`` becomes ``UNBOUNDED``, no rate limit, as Pinocchio reads it), and the
    names of those joints in file order. Text without a continuous joint is returned unchanged."""
    if "continuous" not in urdf_text:
        return urdf_text, ()
    try:
        root = ET.fromstring(urdf_text)
    except ET.ParseError as exc:
        raise ModelError(f"cannot parse URDF: not XML ({exc})") from exc
    names = []
    for joint in root.iter("joint"):
        if joint.get("type") != "continuous":
            continue
        joint.set("type", "revolute")
        limit = joint.find("limit")
        if limit is None:
            limit = ET.SubElement(joint, "limit")
        for attr, default in (("effort", "0"), ("velocity", repr(UNBOUNDED))):
            limit.set(attr, limit.get(attr, default))  # no velocity: no rate limit (inf)
        limit.set("lower", repr(-UNBOUNDED))
        limit.set("upper", repr(UNBOUNDED))
        names.append(str(joint.get("name")))
    if not names:
        return urdf_text, ()
    return ET.tostring(root, encoding="unicode"), tuple(names)
