"""``reactionless plan`` (the image-space RRT) and ``reactionless servo`` (the direct baseline).

Both write a plan file, print a Table II-style summary (or one JSON object) and exit 0 on
success, 1 on a failure (the best partial plan is written), 130 when interrupted.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from reactionless.cli.common import (
    EXIT_FAILURE,
    EXIT_INTERRUPTED,
    EXIT_OK,
    Stop,
    check_folder,
    check_writable,
    jsonable,
    progress_bar,
    show_progress,
)
from reactionless.errors import OptionsError

#: Exit code of each outcome status: only ``success`` exits 0; an ``unsettled`` plan (goal
#: radius reached, not at rest) exits 1 like a failure.
EXIT_CODES = {
    "success": EXIT_OK,
    "unsettled": EXIT_FAILURE,
    "failure": EXIT_FAILURE,
    "interrupted": EXIT_INTERRUPTED,
}


def register(sub) -> None:
    pl = sub.add_parser(
        "plan",
        help="plan a path for a scenario (writes a plan file)",
        description="Plan a reactionless visual-servoing path with the "
        "image-space RRT, print a Table II-style summary and write the plan file.",
    )
    scenario_arguments(pl, "plan.npz")
    pl.add_argument("--max-iterations", type=int, help="iteration budget (overrides the scenario)")
    pl.add_argument(
        "--time-limit", type=float, help="wall-time budget [s] (overrides the scenario)"
    )
    pl.set_defaults(func=run_plan)

    sv = sub.add_parser(
        "servo",
        help="direct reactionless visual servoing, no planning (the baseline)",
        description="Servo with s_dot = -lambda (s - s_d) through the reactionless law until "
        "convergence, a constraint violation or --duration; same outputs as plan.",
    )
    scenario_arguments(sv, "servo.npz")
    sv.add_argument("--duration", type=float, default=60.0, help="simulated time limit [s] (60)")
    sv.set_defaults(func=run_servo, max_iterations=None, time_limit=None)


def scenario_arguments(p: argparse.ArgumentParser, out_default: str) -> None:
    """The options ``plan`` and ``servo`` share."""
    p.add_argument(
        "--scenario", default="symmetric", help="built-in name or .toml path (default: symmetric)"
    )
    p.add_argument(
        "--features",
        type=int,
        default=None,
        metavar="N",
        help="features in all: 3 per camera (centroid and area) or 5 (plus one corner), "
        "so 6 or 10 for two cameras; default: the scenario's",
    )
    p.add_argument(
        "--seed", type=int, default=0, help="random seed (default 0); same seed, same plan"
    )
    p.add_argument("--out", default=out_default, help=f"plan file to write (default {out_default})")
    p.add_argument("--figures", metavar="DIR", help="also draw the paper's figures into DIR")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object")
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    p.add_argument(
        "--preset",
        default=None,
        metavar="NAME",
        help="planner preset (paper or default) under the scenario's other [planner] keys "
        "(default: the scenario's 'preset', else default; docs/planner.md, Presets)",
    )


def check_arguments(args: argparse.Namespace) -> None:
    """Refuse out-of-range numbers before any work is done."""
    if args.max_iterations is not None and args.max_iterations < 1:
        raise OptionsError(f"--max-iterations: expected an integer >= 1, got {args.max_iterations}")
    if args.time_limit is not None and not args.time_limit > 0:
        raise OptionsError(f"--time-limit: expected a number > 0 [s], got {args.time_limit}")
    if args.seed < 0:
        raise OptionsError(f"--seed: expected an integer >= 0, got {args.seed}")
    duration = getattr(args, "duration", None)
    if duration is not None and not (duration > 0 and math.isfinite(duration)):
        raise OptionsError(f"--duration: expected a finite number > 0 [s], got {duration}")


def run_plan(args: argparse.Namespace, servo: bool = False) -> int:
    from dataclasses import replace

    from reactionless.metrics import plan_summary
    from reactionless.planfile import read_plan, write_plan
    from reactionless.planner import ImageSpaceRRT
    from reactionless.planner.constraints import sample_clearance
    from reactionless.scenario import desired_configuration, load_scenario

    check_arguments(args)
    out = Path(args.out)
    check_writable(args.out)
    if args.figures is not None:
        check_folder(args.figures, "--figures")
    sc = load_scenario(args.scenario, features=args.features)
    opts = sc.options
    if args.preset is not None:  # the preset first, the file's other keys over it
        opts = sc.options_with_preset(args.preset)
    over = {}
    if args.max_iterations is not None:
        over["max_iterations"] = args.max_iterations
    if args.time_limit is not None:
        over["time_limit"] = args.time_limit
    if over:
        opts = replace(opts, **over)
    system = sc.system()
    # One signal scope for planning and writing: a Ctrl-C during the write only raises the
    # flag, so the partial plan is still written.
    with Stop() as stop:
        if servo:
            from reactionless.planner import DirectServo

            result = DirectServo(system, opts, time_limit=args.duration).run(
                sc.q_init, sc.desired_features, should_stop=stop
            )
        else:
            planner = ImageSpaceRRT(system, opts)
            bar = progress_bar(show_progress(args), opts.max_iterations)

            def update(p) -> None:
                assert bar is not None
                bar.n = p.iterations
                bar.set_postfix_str(f"nodes={p.nodes} dist={p.best_distance:.2f}", refresh=False)
                bar.refresh()

            try:
                result = planner.plan(
                    sc.q_init,
                    sc.desired_features,
                    seed=args.seed,
                    progress=update if bar is not None else None,
                    should_stop=stop,
                    progress_every=25,
                )
            finally:
                if bar is not None:
                    bar.close()
        extra = {}
        if sc.desired_theta is not None:
            qd = desired_configuration(sc.robot, sc.q_init, sc.desired_theta)
            obs = system.observe(sc.robot.camera_poses(qd))
            extra["desired_corners_px"] = np.array([o.corners_px for o in obs])
        clearance = sample_clearance(sc.robot, sc.mounts, opts, result.trajectory.q)
        path = write_plan(
            out,
            result,
            sc.robot,
            sc.mounts,
            opts,
            jsonable(sc.data),
            extra_meta={"min_clearance_m": clearance},
            extra_arrays=extra,
        )
    summary = plan_summary(result, sc.robot.arm_joints, len(sc.mounts), plan_file=str(path))
    summary["min_clearance_m"] = clearance
    figures = []
    if args.figures:  # matplotlib is imported only when figures are asked for (start-up)
        from reactionless.figures import draw_figures

        figures = draw_figures(read_plan(path), args.figures)
    if args.json:
        print(json.dumps(summary))
    elif not args.quiet:
        print_summary(summary, result, sc, args.seed, system.m)
        if figures:
            names = ", ".join(p.name for p in figures)
            print(f"figures                     wrote {len(figures)} in {args.figures}/: {names}")
    elif result.outcome.status != "success":
        print(f"reactionless: {result.outcome.status}: {result.outcome.reason}", file=sys.stderr)
    return EXIT_CODES.get(result.outcome.status, EXIT_FAILURE)


def run_servo(args: argparse.Namespace) -> int:
    return run_plan(args, servo=True)


def print_summary(summary: dict, result, scenario, seed: int, nfeat: int) -> None:
    st = result.stats
    lines = [
        f"scenario {scenario.name} ({scenario.nature or 'custom'}), {nfeat} features, seed {seed}",
        f"outcome                     {summary['status']}: {summary['reason']}",
        f"iterations / nodes          {st.iterations} / {st.nodes}   "
        f"(path {summary['path_nodes']} samples, {st.settle_steps} settling)",
        f"wall time                   {summary['wall_time_s']:.2f} s",
        f"total base reaction         {summary['total_base_reaction_rad']:.3g} rad",
        "final joint velocity norm   "
        + "   ".join(
            f"arm {k + 1} {v:.3g} rad/s" for k, v in enumerate(summary["final_joint_velocity_norm"])
        ),
        "final feature error         "
        + "   ".join(
            f"camera {k + 1} {v:.3g} px" for k, v in enumerate(summary["final_feature_error_px"])
        ),
        "rejections                  "
        + ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in st.rejections.items()),
        f"min mu on path              {st.min_mu:.4g} (kg m^2)^3",
        f"min clearance on path       {_clearance(summary['min_clearance_m'])}",
        f"executed drift estimate     {_drift(st)}",
        f"plan file                   wrote {summary['plan_file']}",
    ]
    print("\n".join(lines))


def _drift(st) -> str:
    """The summary's executed-drift estimate and the refinement's substeps (if any)."""
    if st.estimated_drift_rad is None:
        return "not estimated"
    refined = f" (refined to {st.refined_substeps} substeps)" if st.refined_substeps else ""
    return f"{st.estimated_drift_rad:.3g} rad{refined}"


def _clearance(value: float | None) -> str:
    """The summary's clearance: the smallest distance between checked geometries at the
    samples [m]."""
    if value is None:
        return "not checked (collision check off, or no collision geometry in the URDF)"
    return f"{value:.4g} m (at the samples; verify checks the motion between them)"
