"""Benchmarks of ``reactionless`` (issue: performance). Run from the repository root:

    python -m benchmarks            # full run, ~3 minutes; writes docs/performance.md
    python -m benchmarks --quick    # a smoke run on tiny budgets (used by the tests)

Everything is measured in one run on one machine; medians of repeats. Speed is never asserted
in the unit tests: this command reports it, with the targets met or not.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import platform
import pstats
import statistics
import sys
import time
import timeit
import tracemalloc
from dataclasses import replace
from pathlib import Path

import numpy as np
import pinocchio as pin

from reactionless.planner import ImageSpaceRRT, Progress
from reactionless.reproduce import ROWS
from reactionless.scenario import load_scenario
from reactionless.servo import svd_pinv

ROOT = Path(__file__).resolve().parents[1]
#: stage of one iteration -> the functions whose cumulative time it is (file, function name)
STAGES = {
    "sampling": [("sampling.py", "sample")],
    "parent selection": [("criteria.py", "select")],
    "local planner": [("local_planner.py", "local_plan")],
    "joint planner: robot (Pinocchio, momentum maps)": [("robot/model.py", "evaluate")],
    "joint planner: vision (projection, moments, L)": [("servo/system.py", "observe")],
    "joint planner: law (pseudo-inverses, J1, J_r)": [
        ("servo/reactionless.py", "map"),
        ("servo/reactionless.py", "modified_image_jacobian"),
    ],
    "integration": [("robot/model.py", "integrate")],
    "constraints": [("constraints.py", "check"), ("constraints.py", "joints_ok")],
    "tree insertion": [("tree.py", "add")],
    "results (backtracking, measured features)": [("rrt.py", "_result")],
}


def machine() -> dict:
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        from threadpoolctl import threadpool_info

        blas = [
            f"{i['internal_api']} {i.get('version')} ({i['num_threads']} threads)"
            for i in threadpool_info()
        ]
    except ImportError:
        blas = []
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pinocchio": pin.__version__,
        "platform": platform.platform(),
        "blas": blas,
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
    }


def _median_us(fn, number: int, repeat: int = 7) -> float:
    return statistics.median(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e6


def floor(number: int) -> dict:
    """The bare work of one extension, called directly: Pinocchio kinematics, mass matrix and the
    two camera Jacobians; the projection, moments and interaction matrix of both targets; the
    two pseudo-inverses of the law (6x14 and 3x14 SVDs)."""
    sc = load_scenario("symmetric")
    system = sc.system()
    robot = sc.robot
    model, data = robot.model, robot.model.createData()
    q = sc.q_init
    st = system.evaluate(q)
    J1, C = st.J1, st.robot.coupling_inertia
    ids = [model.getFrameId(m.frame) for m in sc.mounts]
    from reactionless.vision import observe

    def pin_part():
        pin.crba(model, data, q, pin.Convention.WORLD)
        pin.updateFramePlacements(model, data)
        for fid in ids:
            pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL)

    poses = [pin.SE3(data.oMf[fid]) for fid in ids] if pin_part() is None else None

    def vision_part():
        for m, M in zip(sc.mounts, poses, strict=True):
            observe(m.camera, m.target, M, system.spec)

    def law_part():
        svd_pinv(J1)
        svd_pinv(C)

    def whole():
        pin_part()
        vision_part()
        law_part()

    return {
        "pinocchio_us": _median_us(pin_part, number),
        "vision_us": _median_us(vision_part, number),
        "pseudo_inverses_us": _median_us(law_part, number),
        "floor_us": _median_us(whole, number),
    }


def per_iteration(seeds: int) -> dict:
    sc = load_scenario("symmetric")
    planner = ImageSpaceRRT(sc.system(), sc.options)
    planner.plan(sc.q_init, sc.desired_features, seed=10**6)  # warm up
    runs = []
    for s in range(seeds):
        r = planner.plan(sc.q_init, sc.desired_features, seed=s)
        runs.append(
            {
                "seed": s,
                "wall_time_s": r.stats.wall_time_s,
                "iterations": r.stats.iterations,
                "nodes": r.stats.nodes,
                "success": r.success,
            }
        )
    us = [r["wall_time_s"] / r["iterations"] * 1e6 for r in runs]
    return {
        "runs": runs,
        "per_iteration_us_median": statistics.median(us),
        "plan_time_s_median": statistics.median(r["wall_time_s"] for r in runs),
    }


def stage_breakdown() -> dict:
    sc = load_scenario("symmetric")
    planner = ImageSpaceRRT(sc.system(), sc.options)
    prof = cProfile.Profile()
    prof.enable()
    res = planner.plan(sc.q_init, sc.desired_features, seed=0)
    prof.disable()
    st = pstats.Stats(prof)
    total = res.stats.wall_time_s
    acc = {}
    for stage, funcs in STAGES.items():
        acc[stage] = 0.0
        for (fname, _line, func), (_cc, _nc, _tt, ct, _callers) in st.stats.items():
            if any(fname.endswith(f) and func == g for f, g in funcs):
                acc[stage] += ct
    acc["loop, glue and profiler overhead"] = max(0.0, total - sum(acc.values()))
    it = res.stats.iterations
    return {
        "iterations": it,
        "profiled_total_s": total,
        "stages": {
            k: {"share": v / total, "us_per_iteration_profiled": v / it * 1e6}
            for k, v in sorted(acc.items(), key=lambda kv: -kv[1])
        },
    }


def growing_planner(iterations: int) -> tuple:
    """The symmetric scenario with the goal made unreachable (tiny radius, no goal bias), so
    every iteration just grows the tree."""
    sc = load_scenario("symmetric")
    opts = replace(
        sc.options,
        radius=1e-12,
        goal_bias_period=10**9,
        max_iterations=iterations,
        time_limit=1e9,
        settle=False,
    )
    return sc, ImageSpaceRRT(sc.system(), opts)


def tree_scaling(sizes: tuple[int, ...], window: int) -> dict:
    """Per-iteration time around given tree sizes: the goal is made unreachable (tiny radius,
    no goal bias) so the tree just grows."""
    sc, planner = growing_planner(max(sizes) + window + 10)
    marks: list[tuple[int, int, float]] = []

    def progress(p: Progress) -> None:
        marks.append((p.iterations, p.nodes, time.perf_counter()))

    res = planner.plan(sc.q_init, sc.desired_features, seed=0, progress=progress, progress_every=50)
    out = {}
    for n in sizes:
        a = next(i for i, m in enumerate(marks) if m[1] >= n)
        b = next(i for i, m in enumerate(marks) if m[1] >= n + window)
        out[str(n)] = (marks[b][2] - marks[a][2]) / (marks[b][0] - marks[a][0]) * 1e6
    return {"per_iteration_us": out, "nodes": res.stats.nodes, "iterations": res.stats.iterations}


def memory_per_node(nodes: int) -> dict:
    sc, planner = growing_planner(nodes)
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    res = planner.plan(sc.q_init, sc.desired_features, seed=0)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return {
        "nodes": res.stats.nodes,
        "peak_bytes": peak - base,
        "bytes_per_node": (peak - base) / res.stats.nodes,
    }


def table_rows(seeds: int) -> dict:
    out = {}
    for name, nf in ROWS:
        sc = load_scenario(name, features=nf)
        planner = ImageSpaceRRT(sc.system(), sc.options)
        ts = [
            planner.plan(sc.q_init, sc.desired_features, seed=s).stats.wall_time_s
            for s in range(seeds)
        ]
        out[f"{name}:{nf}"] = statistics.median(ts)
    return out


def report(res: dict) -> str:
    m, f, p = res["machine"], res["floor"], res["per_iteration"]
    ratio = p["per_iteration_us_median"] / f["floor_us"]
    sc = res["tree_scaling"]["per_iteration_us"]
    sizes = sorted(sc, key=int)
    growth = sc[sizes[-1]] / sc[sizes[0]]
    mem = res["memory"]["bytes_per_node"]
    targets = [
        (
            "symmetric 6-feature plan, median",
            f"{p['plan_time_s_median']:.3f} s",
            "<= 0.5 s",
            p["plan_time_s_median"] <= 0.5,
        ),
        ("planner time per iteration / floor", f"{ratio:.2f}x", "<= 2x", ratio <= 2.0),
        (
            f"per iteration at {sizes[-1]} / {sizes[0]} nodes",
            f"{growth:.2f}x",
            "<= 1.5x",
            growth <= 1.5,
        ),
        ("memory per tree node", f"{mem:.0f} B", "<= 2048 B", mem <= 2048),
    ]
    res["targets"] = [
        {"target": t, "measured": v, "bound": b, "met": ok} for t, v, b, ok in targets
    ]
    L = [
        "# Performance",
        "",
        f"Generated by `python -m benchmarks` ({'quick' if res['quick'] else 'full'} run) on "
        f"{m['date']}: {m['cpu']}, {m['cores']} cores, Python {m['python']}, NumPy {m['numpy']}, "
        f"Pinocchio {m['pinocchio']}; BLAS: {', '.join(m['blas']) or 'unknown'}. All figures below "
        "come from this one run; medians of repeats.",
        "",
        "## Targets",
        "",
        "| target | measured | bound | met |",
        "|---|---|---|---|",
    ]
    L += [f"| {t} | {v} | {b} | {'met' if ok else '**not met**'} |" for t, v, b, ok in targets]
    L += [
        "",
        "## The floor: the bare work of one extension",
        "",
        "Called directly in a tight loop at one configuration of the symmetric scenario.",
        "",
        "| part | µs |",
        "|---|---|",
        f"| Pinocchio: CRBA (mass matrix and joint Jacobians), frame placements, two camera Jacobians | {f['pinocchio_us']:.1f} |",
        f"| vision: projection, exact moments and interaction matrix of both targets | {f['vision_us']:.1f} |",
        f"| the two pseudo-inverses of the law (SVD of J1 6x14 and of J_s 3x14) | {f['pseudo_inverses_us']:.1f} |",
        f"| **floor (all three)** | **{f['floor_us']:.1f}** |",
        "",
        f"Planner, symmetric scenario, 6 features: **{p['per_iteration_us_median']:.0f} µs per "
        f"iteration** (median over {len(p['runs'])} seeds; wall time / iterations, results "
        f"included), **{ratio:.2f}x the floor**; plan time median {p['plan_time_s_median']:.3f} s.",
        "",
        "## Where an iteration goes (cProfile, one plan)",
        "",
        "| stage | share | µs per iteration (under the profiler) |",
        "|---|---|---|",
    ]
    for k, v in res["stages"]["stages"].items():
        L.append(f"| {k} | {v['share'] * 100:.0f} % | {v['us_per_iteration_profiled']:.0f} |")
    L += [
        "",
        "## Tree size",
        "",
        "Per-iteration time as the tree grows (goal unreachable, so every iteration extends the "
        "tree); parent selection uses a k-d tree past 8,192 nodes.",
        "",
        "| nodes | µs per iteration |",
        "|---|---|",
    ]
    L += [f"| {int(n):,} | {sc[n]:.0f} |" for n in sizes]
    L += [
        "",
        f"Peak memory per node: {mem:.0f} bytes (tracemalloc, {res['memory']['nodes']:,} nodes, "
        "symmetric, 6 features).",
        "",
        "## Table II rows: total plan time, median over seeds",
        "",
        "| row | plan time [s] |",
        "|---|---|",
    ]
    L += [f"| {k} | {v:.3f} |" for k, v in res["table_rows"].items()]
    L.append("")
    return "\n".join(L)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m benchmarks",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--quick", action="store_true", help="tiny budgets (a smoke run)")
    ap.add_argument(
        "--out",
        default=None,
        help="Markdown report (default docs/performance.md; quick runs: none)",
    )
    ap.add_argument("--json", default=None, help="JSON results (default benchmarks/results.json)")
    args = ap.parse_args(argv)
    q = args.quick
    res = {"quick": q, "machine": machine()}
    steps = [
        ("floor", lambda: floor(200 if q else 3000)),
        ("per_iteration", lambda: per_iteration(1 if q else 10)),
        ("stages", stage_breakdown),
        (
            "tree_scaling",
            lambda: tree_scaling((200, 600) if q else (1000, 10000, 100000), 100 if q else 1000),
        ),
        ("memory", lambda: memory_per_node(300 if q else 20000)),
        ("table_rows", lambda: table_rows(1 if q else 10)),
    ]
    for name, fn in steps:
        t = time.perf_counter()
        res[name] = fn()
        print(f"{name}: {time.perf_counter() - t:.1f} s", file=sys.stderr)
    md = report(res)
    out = args.out or (None if q else str(ROOT / "docs" / "performance.md"))
    if out:
        Path(out).write_text(md)
    js = args.json or (None if q else str(ROOT / "benchmarks" / "results.json"))
    if js:
        Path(js).write_text(json.dumps(res, indent=1))
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
