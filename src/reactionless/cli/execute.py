"""``reactionless execute PLAN.npz``: fly a plan with joint torques and rendered camera images."""

from __future__ import annotations

import argparse
import json
import sys

from reactionless.cli.common import EXIT_FAILURE, EXIT_OK


def register(sub) -> None:
    """Register the ``execute`` command on the sub-parsers ``sub``."""
    e = sub.add_parser(
        "execute",
        help="fly a plan: joint torques on MuJoCo's dynamics, features from rendered images",
        description="Fly a plan file on a free-floating simulation: the mujoco engine "
        "integrates the true dynamics of the plan's URDF under joint torques from a tracking "
        "controller (free-floating inverse dynamics + PD); the kinematic engine tracks the "
        "joint reference perfectly. Cameras render images (MuJoCo's offscreen renderer, "
        "OpenCV where no GL context can be made); features are measured from the images. "
        "Reports base attitude drift, final image error per camera, peak torques and tracking "
        "error (docs/execution.md). Exit 0 when the targets hold, 1 when one does not, 2 on "
        "bad input (e.g. a robot whose inertias are not physical).",
    )
    e.add_argument("plan", help="plan file (.npz)")
    e.add_argument(
        "--engine",
        choices=["kinematic", "mujoco"],
        default="mujoco",
        help="mujoco (default): torques on the true dynamics; kinematic: perfect "
        "tracking, base from momentum conservation",
    )
    e.add_argument(
        "--rate", type=float, default=1000.0, metavar="HZ", help="control rate [Hz] (default 1000)"
    )
    e.add_argument(
        "--camera-rate", type=float, default=30.0, metavar="HZ", help="image rate [Hz] (default 30)"
    )
    e.add_argument(
        "--noise",
        type=float,
        default=0.0,
        metavar="PX",
        help="Gaussian measurement noise, standard deviation [px] (default 0)",
    )
    e.add_argument(
        "--closed-loop",
        action="store_true",
        help="correct the measured feature error with the reactionless law",
    )
    e.add_argument("--gain", type=float, default=1.0, help="closed-loop gain [1/s] (default 1)")
    e.add_argument(
        "--error-filter",
        type=float,
        default=1.0,
        help="closed loop: time constant [s] of the image-error low-pass (default 1; 0: none)",
    )
    e.add_argument(
        "--hold",
        type=float,
        default=1.0,
        metavar="S",
        help="time flown after the plan's end [s] (default 1)",
    )
    e.add_argument(
        "--renderer",
        choices=["auto", "mujoco", "opencv"],
        default="auto",
        help="auto (default): MuJoCo's renderer if a GL context can be made",
    )
    e.add_argument("--seed", type=int, default=0, help="seed of the noise (default 0)")
    e.add_argument("--out", default="execution.npz", help="execution file (default execution.npz)")
    e.add_argument("--figures", metavar="DIR", help="also draw the flight's figures into DIR")
    e.add_argument("--json", action="store_true", help="print exactly one JSON object")
    e.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    e.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from reactionless.execution import ExecutionOptions, execute_plan, write_execution
    from reactionless.planfile import read_plan

    plan = read_plan(args.plan)
    options = ExecutionOptions(
        engine=args.engine,
        rate=args.rate,
        camera_rate=args.camera_rate,
        noise=args.noise,
        closed_loop=args.closed_loop,
        gain=args.gain,
        error_filter=args.error_filter,
        hold=args.hold,
        renderer=args.renderer,
        seed=args.seed,
    )
    bar = None
    if not (args.json or args.quiet) and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=100, desc="execute", unit="%", leave=False)

    def progress(frac: float) -> None:
        if bar is not None:
            bar.n = int(100 * frac)
            bar.refresh()

    result = execute_plan(plan, options, progress)
    if bar is not None:
        bar.close()
    written = [write_execution(args.out, result, plan)]
    if args.figures:
        from reactionless.execution.figures import draw_execution_figures

        written += draw_execution_figures(result, args.figures)
    s = result.summary()
    s["files"] = [str(p) for p in written]
    if args.json:
        print(json.dumps(s))
    elif not args.quiet or s["status"] != "success":
        fe = ", ".join(f"{k} {v:.3g}" for k, v in s["final_error_px"].items())
        note = f" ({s['renderer_note']})" if s["renderer_note"] else ""
        print(
            f"engine {s['engine']}, renderer {s['renderer']}{note}, "
            f"{'closed' if s['closed_loop'] else 'open'} loop, noise {s['noise_px']:g} px"
        )
        print(
            f"attitude drift     max {s['attitude_drift_max_rad']:.3g} rad, "
            f"final {s['attitude_drift_final_rad']:.3g} rad"
        )
        print(f"final image error  {fe} px (from the rendered images)")
        print(f"peak joint torque  {s['peak_torque_ratio']:.3g} x the URDF effort limit")
        print(
            f"joint tracking     max {s['tracking_error_max_rad']:.3g} rad, "
            f"final {s['tracking_error_final_rad']:.3g} rad"
        )
        occ = ", ".join(
            f"{k} {v['occluded_samples']}"
            + (f" (first {v['first_time_s']:.3f} s)" if v["first_time_s"] is not None else "")
            for k, v in s["occlusion"].items()
        )
        print(f"hidden corners     {occ or s['occlusion_note']} images with a link in the way")
        print(
            f"status             {s['status']}"
            + (f": {'; '.join(s['reasons'])}" if s["reasons"] else "")
        )
        for p in written:
            print(f"wrote {p}")
    return EXIT_OK if s["status"] == "success" else EXIT_FAILURE
