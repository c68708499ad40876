"""Command-line interface: ``reactionless COMMAND``.

Every user error becomes one line on stderr and exit code 2; planning failures are results
(exit 1 with the best partial plan written); Ctrl-C or SIGTERM saves what is done (exit 130).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import os
import signal
import sys
from pathlib import Path
from typing import Any

import numpy as np

from reactionless.errors import ReactionlessError

EXIT_OK, EXIT_FAILURE, EXIT_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130


class _Stop:
    """Flag raised by SIGINT / SIGTERM while a long command runs."""

    def __init__(self) -> None:
        self.requested = False
        self._old: dict[int, Any] = {}

    def __enter__(self) -> _Stop:
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._handler)
        return self

    def _handler(self, signum, frame) -> None:
        if self.requested:  # second Ctrl-C: give up at once
            raise KeyboardInterrupt
        self.requested = True

    def __exit__(self, *exc) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)

    def __call__(self) -> bool:
        return self.requested


def _fmt(x: float) -> str:
    return f"{x:.3g}" if (x == 0 or 1e-3 <= abs(x) < 1e4) else f"{x:.2e}"


# -- robot ----------------------------------------------------------------------------------------
def cmd_robot(args: argparse.Namespace) -> int:
    from reactionless.robot import FreeFloatingRobot, builtin_urdf
    from reactionless.scenario import load_scenario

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

        draw_model(robot, sc.mounts, q, args.figure)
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
        f"base block H_b   eigenvalues {_fmt(min(info['base_block_eigenvalues']))} .. "
        f"{_fmt(max(info['base_block_eigenvalues']))}, condition {info['cond_base_block']:.3g}",
        f"coupling I~_bm   condition {info['cond_coupling_inertia']:.3g}",
        f"full mass matrix smallest eigenvalue {info['min_eig_full_mass_matrix']:.3g}"
        + ("  (singular: Table I has a massless link 7)" if args.variant == "table1" else ""),
        "at home, symmetric-scenario targets:",
    ]
    for nf, d in mus.items():
        lines.append(
            f"  {nf:>2} features   mu = {d['mu']:.4g} (kg m^2)^3, cond(J1) = {d['cond_J1']:.3g}"
        )
    print("\n".join(lines))
    return EXIT_OK


# -- scenarios ------------------------------------------------------------------------------------
def cmd_scenarios(args: argparse.Namespace) -> int:
    from reactionless.scenario import builtin_scenarios, load_scenario

    rows = []
    for name in builtin_scenarios():
        sc = load_scenario(name)
        rows.append({"name": name, "nature": sc.nature, "description": sc.description})
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        w = max(len(r["name"]) for r in rows)
        for r in rows:
            print(f"{r['name']:<{w}}  {r['description']}")
    return EXIT_OK


def cmd_scenario_show(args: argparse.Namespace) -> int:
    from reactionless.scenario import load_scenario, scenario_text

    load_scenario(args.name)  # validate before showing
    text, _, _ = scenario_text(args.name)
    sys.stdout.write(text)
    return EXIT_OK


# -- plan -----------------------------------------------------------------------------------------
def _check_writable(path: Path, option: str = "--out") -> None:
    """Refuse an output file that cannot be written, before any work is done."""
    from reactionless.errors import PlanFileError

    parent = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise PlanFileError(
            f"{option} {str(path)!r} is a folder; give a file name such as "
            f"{str(path / 'plan.npz')!r}"
        )
    if not parent.is_dir():
        what = "is not a folder" if parent.exists() else "does not exist"
        raise PlanFileError(f"{option} {str(path)!r}: folder {str(parent)!r} {what}")
    if not _can_create_in(parent):
        raise PlanFileError(f"{option} {str(path)!r}: folder {str(parent)!r} is not writable")


def _check_folder(path: Path, option: str) -> None:
    """Refuse an output folder that is a file or cannot be created or written."""
    from reactionless.errors import PlanFileError

    if path.exists() and not path.is_dir():
        raise PlanFileError(f"{option} {str(path)!r} is a file, expected a folder")
    base = path
    while not base.exists() and base != base.parent:
        base = base.parent
    if not base.is_dir():
        raise PlanFileError(f"{option} {str(path)!r}: {str(base)!r} is not a folder")
    if not _can_create_in(base):
        raise PlanFileError(f"{option} {str(path)!r}: folder {str(base)!r} is not writable")


def _can_create_in(folder: Path) -> bool:
    """Whether a file can really be created in ``folder`` (a probe: permissions, read-only
    file systems and quotas all count)."""
    import tempfile

    try:
        fd, tmp = tempfile.mkstemp(prefix=".reactionless-probe.", dir=folder)
    except OSError:
        return False
    os.close(fd)
    os.unlink(tmp)
    return True


def _print_summary(summary: dict, result, scenario, seed: int, nfeat: int) -> None:
    st = result.stats
    n = len(summary["final_joint_velocity_norm"])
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
        f"plan file                   {summary['plan_file']}",
    ]
    del n
    print("\n".join(lines))


def _progress_bar(enabled: bool, max_iterations: int):
    if not enabled:
        return None, None
    from tqdm import tqdm

    bar = tqdm(total=max_iterations, unit="it", file=sys.stderr, dynamic_ncols=True, leave=False)

    def update(p) -> None:
        bar.n = p.iterations
        bar.set_postfix_str(f"nodes={p.nodes} dist={p.best_distance:.2f}", refresh=False)
        bar.refresh()

    return bar, update


def cmd_plan(args: argparse.Namespace, servo: bool = False) -> int:
    from dataclasses import replace

    from reactionless.figures import draw_figures
    from reactionless.metrics import plan_summary
    from reactionless.planfile import read_plan, write_plan
    from reactionless.planner import ImageSpaceRRT
    from reactionless.scenario import desired_configuration, load_scenario

    out = Path(args.out)
    _check_writable(out)
    if args.figures:
        _check_folder(Path(args.figures), "--figures")
    sc = load_scenario(args.scenario, features=args.features)
    opts = sc.options
    over = {}
    if args.max_iterations is not None:
        over["max_iterations"] = args.max_iterations
    if args.time_limit is not None:
        over["time_limit"] = args.time_limit
    if over:
        opts = replace(opts, **over)
    system = sc.system()
    show = not (args.quiet or args.json) and sys.stderr.isatty()
    # One signal scope for planning and writing: a Ctrl-C during the write only raises the
    # flag, so the partial plan is still written.
    with _Stop() as stop:
        if servo:
            from reactionless.planner import DirectServo

            result = DirectServo(system, opts, time_limit=args.duration).run(
                sc.q_init, sc.desired_features, should_stop=stop
            )
        else:
            planner = ImageSpaceRRT(system, opts)
            bar, update = _progress_bar(show, opts.max_iterations)
            try:
                result = planner.plan(
                    sc.q_init,
                    sc.desired_features,
                    seed=args.seed,
                    progress=update,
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
        path = write_plan(
            out, result, sc.robot, sc.mounts, opts, _jsonable(sc.data), extra_arrays=extra
        )
    summary = plan_summary(result, sc.robot.arm_joints, len(sc.mounts), plan_file=str(path))
    if args.figures:
        draw_figures(read_plan(path), args.figures)
    if args.json:
        print(json.dumps(summary))
    elif not args.quiet:
        _print_summary(summary, result, sc, args.seed, system.m)
        if args.figures:
            print(f"figures                     {args.figures}/")
    elif result.outcome.status != "success":
        print(f"reactionless: {result.outcome.status}: {result.outcome.reason}", file=sys.stderr)
    return {"success": EXIT_OK, "failure": EXIT_FAILURE, "interrupted": EXIT_INTERRUPTED}[
        result.outcome.status
    ]


def _jsonable(d: Any) -> Any:
    if isinstance(d, dict):
        return {k: _jsonable(v) for k, v in d.items()}
    if isinstance(d, list):
        return [_jsonable(v) for v in d]
    if isinstance(d, float) and not math.isfinite(d):
        return str(d)
    return d


# -- verify / figures -----------------------------------------------------------------------------
def cmd_verify(args: argparse.Namespace) -> int:
    from reactionless.planfile import read_plan
    from reactionless.verify import verify_plan

    verdict = verify_plan(read_plan(args.plan))
    if args.json:
        print(json.dumps(verdict.to_dict()))
    else:
        print(f"plan {args.plan}: outcome {verdict.status}")
        print(f"{'check':<27} {'value':>11} {'threshold':>11}  {'unit':<18} result  detail")
        for c in verdict.checks:
            print(
                f"{c.name:<27} {c.value:>11.3g} {c.threshold:>11.3g}  {c.unit:<18} "
                f"{'ok' if c.passed else 'FAIL':<6}  {c.detail}"
            )
        print("all checks hold" if verdict.passed else "verification FAILED")
    return EXIT_OK if verdict.passed else EXIT_FAILURE


def cmd_figures(args: argparse.Namespace) -> int:
    from reactionless.figures import draw_figures
    from reactionless.planfile import read_plan

    paths = draw_figures(read_plan(args.plan), args.out)
    if not args.quiet:
        for p in paths:
            print(p)
    return EXIT_OK


def cmd_servo(args: argparse.Namespace) -> int:
    return cmd_plan(args, servo=True)


def cmd_reproduce(args: argparse.Namespace) -> int:
    import time

    from reactionless.reproduce import ROWS, aggregate, make_jobs, run_all
    from reactionless.reproduce_report import write_outputs

    out = Path(args.out)
    _check_folder(out, "--out")
    if args.seeds < 1 or (args.workers is not None and args.workers < 1):
        from reactionless.errors import OptionsError

        raise OptionsError("--seeds and --workers must be >= 1")
    workers = args.workers or os.cpu_count() or 1
    rows_sel: list[tuple[str, int]] = list(ROWS)
    if args.rows:
        rows_sel = []
        for item in args.rows.split(","):
            name, _, nf = item.partition(":")
            if (name, int(nf or 6)) not in ROWS:
                from reactionless.errors import OptionsError

                raise OptionsError(
                    f"--rows {item!r}: not a Table II row; choose from "
                    + ", ".join(f"{n}:{f}" for n, f in ROWS)
                )
            rows_sel.append((name, int(nf or 6)))
    jobs = make_jobs(args.seeds, tuple(rows_sel), extras=not args.no_extras)
    show = not (args.quiet or args.json) and sys.stderr.isatty()
    bar = None
    if show:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), unit="run", file=sys.stderr, dynamic_ncols=True, leave=False)

    def progress(done: int, total: int) -> None:
        if bar is not None:
            bar.n = done
            bar.refresh()

    t0 = time.perf_counter()
    with _Stop() as stop:
        try:
            rows = run_all(jobs, workers, progress, should_stop=stop)
        finally:
            if bar is not None:
                bar.close()
        interrupted = stop.requested
    wall = time.perf_counter() - t0
    agg = aggregate(rows)
    agg["seeds"] = args.seeds
    agg["runs"] = len(rows)
    agg["wall_time_s"] = wall
    agg["interrupted"] = interrupted
    command = f"reactionless reproduce --seeds {args.seeds} --out {args.out}"
    if args.rows:
        command += f" --rows {args.rows}"
    if args.no_extras:
        command += " --no-extras"
    if args.report:
        command += f" --report {args.report}"
    if rows:
        # interrupted: the tables now, no figures (exit within a second)
        write_outputs(rows, agg, out, args.seeds, wall, command, args.report, draw=not interrupted)
    if args.json:
        print(json.dumps(agg))
    elif not args.quiet:
        print((out / "table.md").read_text() if rows else "no run finished")
        print(
            f"\nwrote {out}/runs.csv, table.md, results.md, results.json and figures "
            f"({len(rows)} runs, {wall:.0f} s)"
        )
    if interrupted:
        return EXIT_INTERRUPTED
    table_rows = agg["rows"]
    ok = bool(table_rows) and all(r["success_rate"] >= 0.95 for r in table_rows)
    return EXIT_OK if ok else EXIT_FAILURE


def cmd_campaign(args: argparse.Namespace) -> int:
    from reactionless.campaign import cli_main

    with _Stop() as stop:
        return cli_main(args, should_stop=stop)


def _scenario_arguments(p: argparse.ArgumentParser, out_default: str) -> None:
    """The options ``plan`` and ``servo`` share."""
    p.add_argument(
        "--scenario", default="symmetric", help="built-in name or .toml path (default: symmetric)"
    )
    p.add_argument(
        "--features",
        type=int,
        choices=[6, 10],
        default=None,
        help="6 (centroid and area per camera) or 10 (plus one corner); "
        "default: the scenario's, else 6",
    )
    p.add_argument(
        "--seed", type=int, default=0, help="random seed (default 0); same seed, same plan"
    )
    p.add_argument("--out", default=out_default, help=f"plan file to write (default {out_default})")
    p.add_argument("--figures", metavar="DIR", help="also draw the paper's figures into DIR")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object")
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")


# -- parser ---------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    from reactionless import __version__

    p = argparse.ArgumentParser(
        prog="reactionless",
        description="Plan reactionless visual-servoing paths for free-floating space robots "
        "(image-space RRT with a task-priority reactionless law).",
        epilog="Exit codes: 0 success, 1 no path within the budget or a failed check, "
        "2 bad input, 130 interrupted. 'reactionless COMMAND --help' explains each command.",
    )
    p.add_argument("--version", action="version", version=f"reactionless {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    r = sub.add_parser(
        "robot",
        help="show the built-in dual-arm robot model",
        description="Print the model summary: DoF, masses, camera frames, "
        "conditioning and the singularity index mu at the home configuration.",
    )
    r.add_argument(
        "--variant",
        choices=["table1", "physical"],
        default="table1",
        help="Table I as printed (default) or the physically consistent variant",
    )
    r.add_argument("--json", action="store_true", help="print one JSON object")
    r.add_argument("--urdf", action="store_true", help="print the URDF text instead")
    r.add_argument(
        "--figure", metavar="PNG", help="also draw the robot at home with its camera frusta"
    )
    r.set_defaults(func=cmd_robot)

    s = sub.add_parser(
        "scenarios",
        help="list the shipped scenarios",
        description="List the built-in scenarios (use one with plan --scenario NAME).",
    )
    s.add_argument("--json", action="store_true", help="print a JSON list")
    s.set_defaults(func=cmd_scenarios)

    sc = sub.add_parser(
        "scenario",
        help="show one scenario as TOML",
        description="Scenario tools. 'scenario show NAME' prints a scenario as "
        "TOML, ready to copy into a file and edit.",
    )
    scs = sc.add_subparsers(dest="scenario_command", metavar="ACTION")
    show = scs.add_parser("show", help="print a scenario as TOML")
    show.add_argument("name", help="built-in scenario name or a .toml path")
    show.set_defaults(func=cmd_scenario_show)

    def scenario_help(_args: argparse.Namespace) -> int:
        sc.print_help()
        return EXIT_INPUT

    sc.set_defaults(func=scenario_help)

    pl = sub.add_parser(
        "plan",
        help="plan a path for a scenario (writes a plan file)",
        description="Plan a reactionless visual-servoing path with the "
        "image-space RRT, print a Table II-style summary and write the plan file.",
    )
    _scenario_arguments(pl, "plan.npz")
    pl.add_argument("--max-iterations", type=int, help="iteration budget (overrides the scenario)")
    pl.add_argument(
        "--time-limit", type=float, help="wall-time budget [s] (overrides the scenario)"
    )
    pl.set_defaults(func=cmd_plan)

    sv = sub.add_parser(
        "servo",
        help="direct reactionless visual servoing, no planning (the baseline)",
        description="Servo with s_dot = -lambda (s - s_d) through the reactionless law until "
        "convergence, a constraint violation or --duration; same outputs as plan.",
    )
    _scenario_arguments(sv, "servo.npz")
    sv.add_argument("--duration", type=float, default=60.0, help="simulated time limit [s] (60)")
    sv.set_defaults(func=cmd_servo, max_iterations=None, time_limit=None)

    rp = sub.add_parser(
        "reproduce",
        help="Table II over many seeds, the ablations and the baseline (docs/results.md)",
        description="Run the five Table II rows over N seeds, the direction-criterion and "
        "singularity ablations, the direct-servo baseline, the feature-update comparison and the "
        "executed-drift remedy, verifying every run; write runs.csv, table.md, results.md, "
        "results.json and figures. Exit 0 when every Table II row succeeds in >= 95 % of seeds.",
    )
    rp.add_argument("--seeds", type=int, default=20, help="seeds per row (default 20)")
    rp.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    rp.add_argument("--out", default="results", help="output folder (default results/)")
    rp.add_argument(
        "--report", metavar="MD", help="also write the report there (e.g. docs/results.md)"
    )
    rp.add_argument(
        "--rows", help="only these Table II rows, e.g. symmetric:6,extremely-unsymmetric:6"
    )
    rp.add_argument(
        "--no-extras",
        action="store_true",
        help="skip the singularity ablation and the scenarios where direct servoing fails",
    )
    rp.add_argument("--json", action="store_true", help="print one JSON object")
    rp.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    rp.set_defaults(func=cmd_reproduce)

    v = sub.add_parser(
        "verify",
        help="re-check a plan file from the file alone",
        description="Rebuild the robot from the stored URDF and re-check momentum, "
        "base rotation, features, limits, field of view and integration at every "
        "sample. Exit 0 only when every check holds.",
    )
    v.add_argument("plan", help="plan file (.npz)")
    v.add_argument("--json", action="store_true", help="print one JSON object")
    v.set_defaults(func=cmd_verify)

    f = sub.add_parser(
        "figures",
        help="draw the paper's figures from a plan file",
        description="Draw Figs. 3, 4a-d, 5a, 5c, 6 and 7b of the paper as PNGs.",
    )
    f.add_argument("plan", help="plan file (.npz)")
    f.add_argument("--out", default="figures", help="output folder (default figures/)")
    f.add_argument("--quiet", action="store_true", help="do not list the files written")
    f.set_defaults(func=cmd_figures)

    cp = sub.add_parser(
        "campaign",
        help="run scenarios x seeds x a grid of planner options, one CSV row per run",
        description="Run a campaign spec (docs/campaigns.md) on local processes or a Dask "
        "cluster; rows are appended as runs finish and runs already in --out are skipped "
        "(resumable). Exit 0 when every run has a row, 1 when some were lost.",
    )
    cp.add_argument("spec", help="campaign spec (.toml)")
    cp.add_argument(
        "--workers", type=int, help="local worker processes (default: the usable cores)"
    )
    cp.add_argument(
        "--scheduler", metavar="ADDRESS", help="existing Dask scheduler, e.g. tcp://head:8786"
    )
    cp.add_argument(
        "--backend",
        choices=["processes", "dask"],
        default="processes",
        help="without --scheduler: local processes (default) or a Dask LocalCluster on 127.0.0.1",
    )
    cp.add_argument("--out", help="results CSV (default: SPEC's name with .csv, here)")
    cp.add_argument("--max-runs", type=int, help="stop after this many new runs")
    cp.add_argument("--json", action="store_true", help="print one JSON summary object")
    cp.add_argument("--quiet", action="store_true", help="print nothing but errors")
    cp.set_defaults(func=cmd_campaign)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    usage = io.StringIO()
    try:
        with contextlib.redirect_stderr(usage):
            args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: one line instead of usage + error
        if exc.code in (0, None):
            raise
        lines = usage.getvalue().strip().splitlines()
        at = next((i for i, line in enumerate(lines) if ": error: " in line), None)
        msg = " ".join(lines[at:]) if at is not None else "reactionless: error: bad arguments"
        print(msg, file=sys.stderr)
        return EXIT_INPUT
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_INPUT
    if getattr(args, "max_iterations", None) is not None and args.max_iterations < 1:
        print(
            f"reactionless: error: --max-iterations: expected an integer >= 1, "
            f"got {args.max_iterations}",
            file=sys.stderr,
        )
        return EXIT_INPUT
    if getattr(args, "time_limit", None) is not None and not args.time_limit > 0:
        print(
            f"reactionless: error: --time-limit: expected a number > 0 [s], got {args.time_limit}",
            file=sys.stderr,
        )
        return EXIT_INPUT
    try:
        return int(args.func(args))
    except ReactionlessError as exc:
        print(f"reactionless: error: {' '.join(str(exc).splitlines())}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("reactionless: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        return EXIT_OK
    except OSError as exc:  # the environment, not the input: still one line, no traceback
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"reactionless: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_INPUT


if __name__ == "__main__":
    sys.exit(main())
