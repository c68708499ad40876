"""``reactionless robot``: a robot's model summary, and ``robot build``: compose a robot URDF."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from reactionless.cli.common import EXIT_OK, check_writable, fmt


def register(sub) -> None:
    r = sub.add_parser(
        "robot",
        help="show a robot model (built-in or a scenario's); 'robot build' composes one",
        description="Print the model summary: DoF, masses, camera frames, conditioning and the "
        "singularity index mu at the home configuration (built-in robot, with the symmetric "
        "scenario's targets) or at a scenario's start (--scenario). "
        "'reactionless robot build SPEC.toml --out robot.urdf' composes a satellite bus with arm "
        "URDFs and cameras (docs/robots.md).",
    )
    r.add_argument(
        "--variant",
        default="table1",  # checked against robot.BUILTIN_VARIANTS (imports pinocchio)
        help="table1: Table I as printed (default); physical: physically consistent; "
        "table1-dh: Table I's inertias read with x along the link (docs/model.md)",
    )
    r.add_argument(
        "--scenario",
        metavar="NAME|PATH",
        help="summarise this scenario's robot at its start, with its cameras and features",
    )
    r.add_argument("--json", action="store_true", help="print one JSON object")
    r.add_argument("--urdf", action="store_true", help="print the URDF text instead")
    r.add_argument(
        "--figure", metavar="PNG", help="also draw the robot at home with its camera frusta"
    )
    r.set_defaults(func=run)
    sub_r = r.add_subparsers(dest="action", metavar="ACTION")
    b = sub_r.add_parser(
        "build",
        help="compose a robot URDF from a SPEC: bus, arm URDFs at mount poses, cameras",
        description="Compose a satellite bus (mass, inertia, box) with arm URDFs at their mount "
        "poses and a camera link on each end effector; write the URDF (mesh paths absolute). "
        "The SPEC format is in docs/robots.md.",
    )
    b.add_argument("spec", metavar="SPEC.toml", help="the robot SPEC")
    b.add_argument("--out", default="robot.urdf", help="URDF file to write (default robot.urdf)")
    b.add_argument("--json", action="store_true", help="print one JSON object")
    b.set_defaults(func=run_build)


def run_build(args: argparse.Namespace) -> int:
    from reactionless.planfile.write import atomic_write_bytes
    from reactionless.robot import FreeFloatingRobot
    from reactionless.robot.builder import load_robot_spec

    check_writable(args.out, "--out", "robot.urdf")
    built = load_robot_spec(args.spec)
    robot = FreeFloatingRobot(built.urdf, built.camera_frames, name=built.name)
    out = Path(args.out)
    atomic_write_bytes(out, lambda f: f.write(built.urdf.encode()))
    info = {
        "name": built.name,
        "urdf": str(out),
        "joints": robot.n_joints,
        "arms": [list(c) for c in built.arm_chains],
        "camera_frames": list(built.camera_frames),
        "total_mass_kg": robot.total_mass,
        "base_mass_kg": built.base_mass,
        "rate_limits": robot.velocity_limit.tolist(),
        "notes": list(built.notes),
    }
    if args.json:
        print(json.dumps(info, indent=2))
        return EXIT_OK
    lines = [
        f"robot            {built.name}: {len(built.arm_chains)} arm(s), {robot.n_joints} joints",
        f"total mass       {robot.total_mass:.3f} kg (base {built.base_mass:g} kg)",
        f"camera frames    {', '.join(built.camera_frames)}",
    ]
    lines += [f"arm {k + 1}            {', '.join(c)}" for k, c in enumerate(built.arm_chains)]
    lines += [f"note             {n}" for n in built.notes]
    lines.append(f"urdf             wrote {out}")
    print("\n".join(lines))
    return EXIT_OK


def run(args: argparse.Namespace) -> int:
    from reactionless.errors import ModelError
    from reactionless.robot import BUILTIN_VARIANTS, FreeFloatingRobot, builtin_urdf
    from reactionless.scenario import load_scenario
    from reactionless.servo import EyeInHandSystem
    from reactionless.vision import FeatureSpec

    if args.variant not in BUILTIN_VARIANTS:
        raise ModelError(
            f"--variant: expected one of {', '.join(BUILTIN_VARIANTS)}, got {args.variant!r}"
        )
    if args.figure is not None:
        check_writable(args.figure, "--figure", "robot.png")
    if args.scenario is not None:
        sc = load_scenario(args.scenario)
        robot, q, label = sc.robot, sc.q_init, f"scenario {sc.name}"
        where = f"at the start of {sc.name}:"
        sysm = sc.system()
        ss = sysm.evaluate(q)
        mus = {str(sysm.m): {"mu": ss.mu, "cond_J1": float(np.linalg.cond(ss.J1))}}
    else:
        if args.urdf:
            sys.stdout.write(builtin_urdf(args.variant))
            return EXIT_OK
        robot = FreeFloatingRobot.builtin(args.variant)
        q, label = robot.home(), f"variant {args.variant}"
        where = "at home, symmetric-scenario targets:"
        # mu at home needs the cameras' targets: those of the built-in symmetric scenario
        sc = load_scenario("symmetric")
        mus = {}
        for nf, spec in (("6", FeatureSpec()), ("10", FeatureSpec(0))):
            ss = EyeInHandSystem(robot, sc.mounts, spec).evaluate(q)
            mus[nf] = {"mu": ss.mu, "cond_J1": float(np.linalg.cond(ss.J1))}
    if args.urdf:
        sys.stdout.write(robot.urdf)
        return EXIT_OK
    st = robot.evaluate(q)
    Hb = st.base_inertia
    info = {
        "name": robot.name,
        "variant": args.variant if args.scenario is None else None,
        "scenario": args.scenario,
        "dof": {"base": 6, "joints": robot.n_joints, "total": robot.nv},
        "joint_names": list(robot.joint_names),
        "continuous_joints": list(robot.continuous_joints),
        "link_masses_kg": robot.link_masses,
        "total_mass_kg": robot.total_mass,
        "camera_frames": list(robot.camera_frames),
        "home_joint_positions_rad": q[7:].tolist(),
        "home_camera_positions_m": [p.translation.tolist() for p in st.camera_poses],
        "base_block_eigenvalues": np.linalg.eigvalsh(Hb).tolist(),
        "cond_base_block": float(np.linalg.cond(Hb)),
        "cond_coupling_inertia": float(np.linalg.cond(st.coupling_inertia)),
        "min_eig_full_mass_matrix": float(np.linalg.eigvalsh(st.mass_matrix).min()),
        "home_singularity_index": mus,
    }
    if args.figure:
        from reactionless.figures import draw_model

        info["figure"] = str(draw_model(robot, sc.mounts, q, args.figure))
    if args.json:
        print(json.dumps(info, indent=2))
        return EXIT_OK
    lines = [
        f"robot            {robot.name} ({label})",
        f"degrees of freedom  6 (free-floating base) + {robot.n_joints} joints = {robot.nv}",
        f"total mass       {robot.total_mass:.3f} kg",
        "link masses [kg] " + ", ".join(f"{k}: {v:g}" for k, v in robot.link_masses.items()),
        f"camera frames    {', '.join(robot.camera_frames)}",
        "home camera positions [m]  "
        + "; ".join(
            "(" + ", ".join(f"{x:.3f}" for x in p.translation + 0.0) + ")" for p in st.camera_poses
        ),
        f"base block H_b   eigenvalues {fmt(min(info['base_block_eigenvalues']))} .. "
        f"{fmt(max(info['base_block_eigenvalues']))}, condition {info['cond_base_block']:.3g}",
        f"coupling I~_bm   condition {info['cond_coupling_inertia']:.3g}",
        f"full mass matrix smallest eigenvalue {info['min_eig_full_mass_matrix']:.3g}"
        + (
            "  (singular: Table I has a massless link 7)"
            if info["min_eig_full_mass_matrix"] < 1e-9
            else ""
        ),
        where,
    ]
    for nf, d in mus.items():
        lines.append(
            f"  {nf:>2} features   mu = {d['mu']:.4g} (kg m^2)^3, cond(J1) = {d['cond_J1']:.3g}"
        )
    if args.figure:
        lines.append(f"figure           wrote {info['figure']}")
    print("\n".join(lines))
    return EXIT_OK
