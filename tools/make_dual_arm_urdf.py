"""Generate the built-in dual-arm URDF files from Table I of the paper.

Run ``python tools/make_dual_arm_urdf.py`` to rewrite ``src/reactionless/robot/data/*.urdf``,
``--check`` to verify the committed files are what this script produces (the tests do that).
Every kinematic choice the paper leaves open is documented in ``docs/model.md``.

Variants (``reactionless.robot.BUILTIN_VARIANTS``):

- ``table1``: Table I as printed, each link's ``(Ixx, Iyy, Izz)`` in our link frame, whose z axis
  runs along the link.
- ``table1-dh``: the other reading of Table I. Its inertia pattern (link 4: ``(0.1, 115.8, 115.8)``,
  small about x) fits a frame with **x along the link**, as in Denavit-Hartenberg frames. Mapping
  that frame's ``(x, y, z)`` onto ours ``(z, x, y)`` (a proper rotation: the link axis x onto our
  z, the DH joint axis z onto our pitch axis y) gives our ``(Ixx, Iyy, Izz) = (Iyy, Izz, Ixx)`` of
  the table. Masses, lengths and axes unchanged.
- ``physical``: the nearest physically valid inertias and a camera mass on link 7.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

DATA = Path(__file__).resolve().parents[1] / "src" / "reactionless" / "robot" / "data"

# Table I: satellite and the seven links of each arm (mass [kg], principal inertias [kg m^2]).
BASE_MASS = 500.0
BASE_INERTIA = (1283.6, 1283.6, 1283.6)
BASE_SIZE = 0.5  # cube edge [m]
LINK_LENGTH = 1.0  # [m], every link
LINK_RADIUS = 0.04  # [m], visual cylinder and collision capsule of every link
LINK_MASS = (3.0, 0.63, 0.756, 6.85, 7.606, 0.653, 0.0)
LINK_INERTIA = (
    (0.1, 0.0, 0.0),
    (0.1, 0.0, 0.0),
    (0.0, 80.4, 0.0),
    (0.1, 115.8, 115.8),
    (0.1, 0.0, 0.0),
    (0.0, 0.0, 0.0),
    (0.0, 0.0, 0.0),
)
#: The variants this script writes, one URDF each: ``dual_arm_<variant>.urdf``.
VARIANTS = ("table1", "physical", "table1-dh")
# Joint rate limit [rad/s] of every joint (Table I gives none; docs/model.md says why 2 rad/s).
JOINT_VELOCITY_LIMIT = 2.0
# Alternating roll/pitch pattern along the chain: roll about the link axis z, pitch about y.
AXES = ("z", "y", "z", "y", "z", "y", "z")
AXIS_VEC = {"z": "0 0 1", "y": "0 1 0"}

# Physical variant: a camera of this mass [kg] and these inertias [kg m^2] (a 10 cm cube) on link 7.
CAMERA_MASS = 0.5
CAMERA_INERTIA = (CAMERA_MASS * 2 * 0.1**2 / 12,) * 3
MIN_PRINCIPAL = 1e-3  # smallest principal inertia of the physical variant [kg m^2]


def nearest_valid_inertia(diag: tuple[float, float, float]) -> tuple[float, float, float]:
    """Nearest principal inertias (Euclidean) that are positive and satisfy the triangle
    inequalities ``I_a + I_b >= I_c``, with margin ``MIN_PRINCIPAL``."""
    d0 = np.asarray(diag, dtype=float)
    m = MIN_PRINCIPAL
    cons = [
        {"type": "ineq", "fun": lambda x: x[0] + x[1] - x[2] - m},
        {"type": "ineq", "fun": lambda x: x[1] + x[2] - x[0] - m},
        {"type": "ineq", "fun": lambda x: x[0] + x[2] - x[1] - m},
    ]
    res = minimize(
        lambda x: float(np.sum((x - d0) ** 2)),
        x0=np.maximum(d0, 2 * m) + 2 * m,
        jac=lambda x: 2 * (x - d0),
        bounds=[(m, None)] * 3,
        constraints=cons,
        method="SLSQP",
        options={"ftol": 1e-14, "maxiter": 500},
    )
    x = np.round(res.x, 4)
    # Rounding must not break validity: nudge up until every inequality holds.
    while min(x) < m or min(x[0] + x[1] - x[2], x[1] + x[2] - x[0], x[0] + x[2] - x[1]) < 0.5 * m:
        x = x + 1e-4
    return (float(x[0]), float(x[1]), float(x[2]))


def _fmt(v: float) -> str:
    return f"{v:.10g}"


def _inertial(mass: float, com_z: float, inertia: tuple[float, float, float]) -> str:
    ixx, iyy, izz = inertia
    return (
        "    <inertial>\n"
        f'      <origin xyz="0 0 {_fmt(com_z)}" rpy="0 0 0"/>\n'
        f'      <mass value="{_fmt(mass)}"/>\n'
        f'      <inertia ixx="{_fmt(ixx)}" ixy="0" ixz="0" iyy="{_fmt(iyy)}" iyz="0" '
        f'izz="{_fmt(izz)}"/>\n'
        "    </inertial>\n"
    )


def _visual(length: float, radius: float, color: str) -> str:
    return (
        "    <visual>\n"
        f'      <origin xyz="0 0 {_fmt(length / 2)}" rpy="0 0 0"/>\n'
        f'      <geometry><cylinder radius="{_fmt(radius)}" length="{_fmt(length)}"/></geometry>\n'
        f'      <material name="{color}"/>\n'
        "    </visual>\n"
    )


def _collision(length: float, radius: float) -> str:
    """Collision cylinder of a link, joint origin to the next joint (reactionless.robot.collision
    takes every collision cylinder as the capsule with the same axis segment and radius)."""
    return (
        "    <collision>\n"
        f'      <origin xyz="0 0 {_fmt(length / 2)}" rpy="0 0 0"/>\n'
        f'      <geometry><cylinder radius="{_fmt(radius)}" length="{_fmt(length)}"/></geometry>\n'
        "    </collision>\n"
    )


def dh_reading(inertia: tuple[float, float, float]) -> tuple[float, float, float]:
    """Table I's ``(Ixx, Iyy, Izz)`` read in a frame with x along the link (DH style), expressed
    in our link frame (z along the link, y the pitch axis): ``(Iyy, Izz, Ixx)``."""
    ixx, iyy, izz = inertia
    return (iyy, izz, ixx)


def make_urdf(variant: str) -> str:
    """URDF text of the dual-arm robot; ``variant`` is one of :data:`VARIANTS`."""
    if variant not in VARIANTS:
        raise ValueError(variant)
    phys = variant == "physical"
    h = BASE_SIZE / 2
    out = [
        '<?xml version="1.0"?>\n',
        "<!-- Generated by tools/make_dual_arm_urdf.py: do not edit by hand. -->\n",
        f"<!-- 14-DoF dual-arm free-floating space robot, Table I, variant {variant!r}. -->\n",
        f'<robot name="dual_arm_{variant}">\n',
        '  <material name="gold"><color rgba="0.85 0.7 0.2 1"/></material>\n',
        '  <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>\n',
        '  <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>\n',
        '  <link name="base">\n',
        _inertial(BASE_MASS, 0.0, BASE_INERTIA),
        "    <visual>\n"
        f'      <geometry><box size="{_fmt(BASE_SIZE)} {_fmt(BASE_SIZE)} {_fmt(BASE_SIZE)}"/>'
        "</geometry>\n"
        '      <material name="gold"/>\n'
        "    </visual>\n"
        "    <collision>\n"
        f'      <geometry><box size="{_fmt(BASE_SIZE)} {_fmt(BASE_SIZE)} {_fmt(BASE_SIZE)}"/>'
        "</geometry>\n"
        "    </collision>\n",
        "  </link>\n",
    ]
    # Arm 1 on the +y face, arm 2 on the -y face. Mount frame: z = outward face normal,
    # x = world +x, so the pitch joints of both arms bend towards +x for positive angles.
    mounts = {
        1: (f"0 {_fmt(h)} 0", "-1.5707963267948966 0 0"),
        2: (f"0 {_fmt(-h)} 0", "1.5707963267948966 0 0"),
    }
    for arm in (1, 2):
        parent = "base"
        for i in range(7):
            name = f"arm{arm}_link{i + 1}"
            jname = f"arm{arm}_joint{i + 1}"
            if i == 0:
                xyz, rpy = mounts[arm]
            else:
                xyz, rpy = f"0 0 {_fmt(LINK_LENGTH)}", "0 0 0"
            out.append(
                f'  <joint name="{jname}" type="revolute">\n'
                f'    <parent link="{parent}"/>\n    <child link="{name}"/>\n'
                f'    <origin xyz="{xyz}" rpy="{rpy}"/>\n'
                f'    <axis xyz="{AXIS_VEC[AXES[i]]}"/>\n'
                '    <limit lower="-3.141592653589793" upper="3.141592653589793" '
                f'effort="100" velocity="{_fmt(JOINT_VELOCITY_LIMIT)}"/>\n'
                "  </joint>\n"
            )
            mass = LINK_MASS[i]
            inertia = LINK_INERTIA[i]
            if variant == "table1-dh":
                inertia = dh_reading(inertia)
            com = LINK_LENGTH / 2
            if phys:
                if i == 6:
                    mass, inertia, com = CAMERA_MASS, CAMERA_INERTIA, LINK_LENGTH
                else:
                    inertia = nearest_valid_inertia(inertia)
            out.append(f'  <link name="{name}">\n')
            if mass > 0:
                out.append(_inertial(mass, com, inertia))
            out.append(_visual(LINK_LENGTH, LINK_RADIUS, "grey"))
            out.append(_collision(LINK_LENGTH, LINK_RADIUS))
            out.append("  </link>\n")
            parent = name
        cam = f"arm{arm}_camera"
        # Arm 2's camera is rolled by pi about its optical axis so that, at home, both images are
        # upright (image y along world -z) and mirror images of each other.
        cam_rpy = "0 0 0" if arm == 1 else "0 0 3.141592653589793"
        out.append(
            f'  <joint name="{cam}_joint" type="fixed">\n'
            f'    <parent link="{parent}"/>\n    <child link="{cam}"/>\n'
            f'    <origin xyz="0 0 {_fmt(LINK_LENGTH)}" rpy="{cam_rpy}"/>\n'
            "  </joint>\n"
            f'  <link name="{cam}">\n'
            "    <visual>\n"
            '      <geometry><box size="0.1 0.1 0.1"/></geometry>\n'
            '      <material name="black"/>\n'
            "    </visual>\n"
            "    <collision>\n"
            '      <geometry><box size="0.1 0.1 0.1"/></geometry>\n'
            "    </collision>\n"
            "  </link>\n"
        )
    out.append("</robot>\n")
    return "".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--check", action="store_true", help="compare instead of writing")
    args = ap.parse_args(argv)
    bad = 0
    if args.check:
        stale = sorted(p.name for p in DATA.glob("dual_arm_*.urdf") if p.stem[9:] not in VARIANTS)
        if stale:
            print(f"{DATA} holds URDFs this script does not write: {', '.join(stale)}")
            bad = 1
    for variant in VARIANTS:
        path = DATA / f"dual_arm_{variant}.urdf"
        text = make_urdf(variant)
        if args.check:
            if not path.exists() or path.read_text() != text:
                print(f"{path} is out of date: run python tools/make_dual_arm_urdf.py")
                bad = 1
        else:
            path.write_text(text)
            print(f"wrote {path}")
    return bad


if __name__ == "__main__":
    sys.exit(main())
