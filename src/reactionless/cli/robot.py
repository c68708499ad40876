"""``reactionless robot``: the built-in dual-arm model summary."""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from reactionless.cli.common import EXIT_OK, check_writable, fmt


def register(sub) -> None:
    r = sub.add_parser(
        "robot",
        help="show the built-in dual-arm robot model",
        description="Print the model summary: DoF, masses, camera frames, "
        "conditioning and the singularity index mu at the home configuration.",
    )
    r.add_argument(
        "--variant",
        default="table1",  # checked against robot.BUILTIN_VARIANTS (imports pinocchio)
        help="table1: Table I as printed (default); physical: physically consistent; "
        "table1-dh: Table I's inertias read with x along the link (docs/model.md)",
    )
    r.add_argument("--json", action="store_true", help="print one JSON object")
    r.add_argument("--urdf", action="store_true", help="print the URDF text instead")
    r.add_argument(
        "--figure", metavar="PNG", help="also draw the robot at home with its camera frusta"
    )
    r.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from reactionless.errors import ModelError
    from reactionless.robot import BUILTIN_VARIANTS, FreeFloatingRobot, builtin_urdf
    from reactionless.scenario import load_scenario

    if args.variant not in BUILTIN_VARIANTS:
        raise ModelError(
            f"--variant: expected one of {', '.join(BUILTIN_VARIANTS)}, got {args.variant!r}"
        )
    if args.figure is not None:
        check_writable(args.figure, "--figure", "robot.png")
    if args.urdf:
        sys.stdout.write(builtin_urdf(args.variant))
        return EXIT_OK
    robot = FreeFloatingRobot.builtin(args.variant)
    q = robot.home()
    st = robot.evaluate(q)
    # mu at home needs the cameras' targets: those of the built-in symmetric scenario
    sc = load_scenario("symmetric")
    from reactionless.servo import EyeInHandSystem
    from reactionless.vision import FeatureSpec

    mus = {}
    for nf, spec in (("6", FeatureSpec()), ("10", FeatureSpec(0))):
        sysm = EyeInHandSystem(robot, sc.mounts, spec)
        ss = sysm.evaluate(q)
        mus[nf] = {"mu": ss.mu, "cond_J1": float(np.linalg.cond(ss.J1))}
    Hb = st.base_inertia
    info = {
        "name": robot.name,
        "variant": args.variant,
        "dof": {"base": 6, "joints": robot.n_joints, "total": robot.nv},
        "joint_names": list(robot.joint_names),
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
        f"robot            {robot.name} (variant {args.variant})",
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
        "at home, symmetric-scenario targets:",
    ]
    for nf, d in mus.items():
        lines.append(
            f"  {nf:>2} features   mu = {d['mu']:.4g} (kg m^2)^3, cond(J1) = {d['cond_J1']:.3g}"
        )
    if args.figure:
        lines.append(f"figure           wrote {info['figure']}")
    print("\n".join(lines))
    return EXIT_OK
