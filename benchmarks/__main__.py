"""Benchmarks of ``reactionless`` (issue: performance). Run from the repository root:

    python -m benchmarks            # full run (see docs/performance.md for its runtime)
    python -m benchmarks --quick    # a smoke run on tiny budgets (used by the tests)
    python -m benchmarks --peers    # OMPL's control planners beside ours (benchmarks/peers.py)
    python -m benchmarks --ratio    # only the per-evaluation ratio target (floor + symmetric 6)
    python -m benchmarks --hard     # only the hard suite's medians (--hard-seeds, default 3)

Everything is measured in one run on one machine; medians of repeats. Speed is never asserted
in the unit tests: this command reports it, with the targets met or not (issue 13): planner
time per law evaluation within the floor; the symmetric 6-feature plan with the default preset
in 0.1 s and every Table II row with the paper preset in 0.3 s (medians over seeds 0-19); the
hard suite in 2 s; and the start-up time of ``reactionless plan --max-iterations 1``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import timeit
import tracemalloc
from dataclasses import replace
from pathlib import Path

import numpy as np
import pinocchio as pin

from benchmarks.stages import stage_breakdown
from reactionless.planner import ImageSpaceRRT, PlannerOptions, Progress
from reactionless.reproduce import ROWS
from reactionless.scenario import builtin_scenarios, load_scenario
from reactionless.servo import svd_pinv

ROOT = Path(__file__).resolve().parents[1]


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
        "load": " / ".join(f"{x:.2f}" for x in os.getloadavg()),
    }


def _median_us(fn, number: int, repeat: int = 7) -> float:
    return statistics.median(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e6


def floor(number: int) -> dict:
    """The bare work of one extension, called directly: Pinocchio kinematics, mass matrix and the
    two camera Jacobians; the projection, moments and interaction matrix of both targets (the
    library's vision, ``EyeInHandSystem.observe``); the two pseudo-inverses of the law (6x14 and
    3x14 SVDs). Beside it, for information only (not part of the floor): the law as the library
    evaluates it now (``ReactionlessLaw.map``: one QR factorisation of [J1; I~_bm] where it is
    well conditioned) and one whole ``EyeInHandSystem.evaluate``."""
    sc = load_scenario("symmetric")
    system = sc.system()
    robot = sc.robot
    model, data = robot.model, robot.model.createData()
    q = sc.q_init
    st = system.evaluate(q)
    J1, C = st.J1, st.robot.coupling_inertia
    ids = [model.getFrameId(m.frame) for m in sc.mounts]

    def pin_part():
        pin.crba(model, data, q, pin.Convention.WORLD)
        pin.updateFramePlacements(model, data)
        for fid in ids:
            pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL)

    poses = [pin.SE3(data.oMf[fid]) for fid in ids] if pin_part() is None else None

    def vision_part():
        system.observe(poses)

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
        "law_map_us": _median_us(lambda: system.law.map(J1, C), number),
        "system_evaluate_us": _median_us(lambda: system.evaluate(q), number),
    }


def _plans(
    name: str, nf: int | None, preset: str | None, seeds: int, warm: bool = True
) -> list[dict]:
    """Plans of one scenario over seeds 0..seeds-1 (after one warm-up plan unless ``warm`` is
    false), without a wall-time budget (iteration budgets as the file says); ``preset`` replaces
    the file's preset (its other planner keys kept), as ``plan --preset`` does."""
    sc = load_scenario(name, features=nf)
    opts = sc.options
    if preset is not None:
        table = {k: v for k, v in sc.data.get("planner", {}).items() if k != "preset"}
        opts = PlannerOptions.from_dict(table, preset=preset)
    # no wall-time budget: a loaded machine must not turn a slow plan into a failed one
    planner = ImageSpaceRRT(sc.system(), replace(opts, time_limit=math.inf))
    if warm:
        planner.plan(sc.q_init, sc.desired_features, seed=10**6)
    runs = []
    for s in range(seeds):
        r = planner.plan(sc.q_init, sc.desired_features, seed=s)
        runs.append(
            {
                "seed": s,
                "wall_time_s": r.stats.wall_time_s,
                "iterations": r.stats.iterations,
                "law_evaluations": r.stats.law_evaluations,
                "nodes": r.stats.nodes,
                "success": r.success,
            }
        )
    return runs


def _summary(runs: list[dict]) -> dict:
    med = statistics.median
    return {
        "runs": runs,
        "plan_time_s_median": med(r["wall_time_s"] for r in runs),
        "per_iteration_us_median": med(r["wall_time_s"] / r["iterations"] * 1e6 for r in runs),
        "per_evaluation_us_median": med(
            r["wall_time_s"] / max(r["law_evaluations"], 1) * 1e6 for r in runs
        ),
        "evaluations_per_iteration_median": med(
            r["law_evaluations"] / r["iterations"] for r in runs
        ),
        "iterations_median": med(r["iterations"] for r in runs),
        "successes": sum(r["success"] for r in runs),
    }


def startup(repeat: int, cold: bool = True) -> dict:
    """Wall time of ``reactionless plan --max-iterations 1`` in a fresh interpreter (imports,
    scenario, one iteration, the plan file), median of ``repeat`` runs with the compiled kernels
    in numba's on-disk cache; with ``cold``, also one run with an empty cache (``NUMBA_CACHE_DIR``
    a fresh directory: the first run after installing, which compiles them)."""
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "reactionless.cli", "plan", "--max-iterations", "1"]
        cmd += ["--quiet", "--out", str(Path(tmp) / "p.npz")]
        subprocess.run(cmd, capture_output=True, check=False, cwd=tmp)  # the cache filled
        for _ in range(repeat):
            t = time.perf_counter()
            subprocess.run(cmd, capture_output=True, check=False, cwd=tmp)
            times.append(time.perf_counter() - t)
        out = {"runs_s": times, "median_s": statistics.median(times), "cold_s": None}
        if cold:
            env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(tmp) / "numba-cache")}
            t = time.perf_counter()
            subprocess.run(cmd, capture_output=True, check=False, cwd=tmp, env=env)
            out["cold_s"] = time.perf_counter() - t
    return out


def default_preset(seeds: int, warm: bool = True) -> dict:
    """The symmetric 6-feature plan with the default preset (the user's; the paper preset's is
    the ``symmetric:6`` Table II row)."""
    return _summary(_plans("symmetric", None, "default", seeds, warm))


def hard_suite(seeds: int) -> dict:
    """Every scenario of the hard suite with its own preset: median plan time over seeds."""
    out = {}
    for name in builtin_scenarios("hard"):
        out[name] = _summary(_plans(name, None, None, seeds))
    return out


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


def table_rows(seeds: int, warm: bool = True) -> dict:
    """Every Table II row with the paper preset (the shipped files name it)."""
    return {f"{name}:{nf}": _summary(_plans(name, nf, None, seeds, warm)) for name, nf in ROWS}


def _targets(res: dict) -> list[tuple[str, str, str, bool | None]]:
    """(target, measured, bound, met) rows; ``met`` is ``None`` for "not measured"."""
    f, p, d = res["floor"], res["per_iteration"], res["default_preset"]
    ratio = p["per_evaluation_us_median"] / f["floor_us"]
    sc = res["tree_scaling"]["per_iteration_us"]
    sizes = sorted(sc, key=int)
    growth = sc[sizes[-1]] / sc[sizes[0]]
    mem = res["memory"]["bytes_per_node"]
    n = len(p["runs"])
    rows: list[tuple[str, str, str, bool | None]] = [
        (
            "planner time per law evaluation / floor (symmetric 6, paper preset)",
            f"{ratio:.2f}x",
            "<= 1.0x",
            ratio <= 1.0,
        ),
        (
            f"symmetric 6 features, default preset, median plan time ({len(d['runs'])} seeds)",
            f"{d['plan_time_s_median']:.3f} s",
            "<= 0.1 s",
            d["plan_time_s_median"] <= 0.1,
        ),
    ]
    for row, v in res["table_rows"].items():
        rows.append(
            (
                f"Table II {row}, paper preset, median plan time ({len(v['runs'])} seeds)",
                f"{v['plan_time_s_median']:.3f} s",
                "<= 0.3 s",
                v["plan_time_s_median"] <= 0.3,
            )
        )
    hard = res.get("hard_suite")
    if hard:
        worst = max(hard, key=lambda k: hard[k]["plan_time_s_median"])
        t = hard[worst]["plan_time_s_median"]
        k = len(hard[worst]["runs"])
        rows.append(
            (
                f"hard suite, every scenario's median plan time ({k} seeds)",
                f"{t:.3f} s (slowest: {worst})",
                "<= 2 s",
                t <= 2.0,
            )
        )
    else:
        rows.append(
            ("hard suite, every scenario's median plan time", "not measured", "<= 2 s", None)
        )
    rows += [
        (
            f"symmetric 6-feature plan, paper preset, median ({n} seeds)",
            f"{p['plan_time_s_median']:.3f} s",
            "<= 0.5 s",
            p["plan_time_s_median"] <= 0.5,
        ),
        (
            "planner time per iteration / floor",
            f"{p['per_iteration_us_median'] / f['floor_us']:.2f}x",
            "<= 2x",
            p["per_iteration_us_median"] / f["floor_us"] <= 2.0,
        ),
        (
            f"per iteration at {sizes[-1]} / {sizes[0]} nodes",
            f"{growth:.2f}x",
            "<= 1.5x",
            growth <= 1.5,
        ),
        ("memory per tree node", f"{mem:.0f} B", "<= 2048 B", mem <= 2048),
    ]
    return rows


def _met(ok: bool | None) -> str:
    return "not measured" if ok is None else ("met" if ok else "**not met**")


def _plan_table(entries: dict) -> list[str]:
    L = [
        "| scenario | plan time [s] | iterations | law evaluations / iteration | µs per "
        "evaluation | µs per iteration | successes |",
        "|---|---|---|---|---|---|---|",
    ]
    for k, v in entries.items():
        L.append(
            f"| {k} | {v['plan_time_s_median']:.3f} | {v['iterations_median']:.0f} | "
            f"{v['evaluations_per_iteration_median']:.2f} | {v['per_evaluation_us_median']:.0f} | "
            f"{v['per_iteration_us_median']:.0f} | {v['successes']}/{len(v['runs'])} |"
        )
    return L


def report(res: dict) -> str:
    m, f, p, d = res["machine"], res["floor"], res["per_iteration"], res["default_preset"]
    ratio = p["per_evaluation_us_median"] / f["floor_us"]
    sc = res["tree_scaling"]["per_iteration_us"]
    sizes = sorted(sc, key=int)
    mem = res["memory"]["bytes_per_node"]
    targets = _targets(res)
    res["targets"] = [
        {"target": t, "measured": v, "bound": b, "met": ok} for t, v, b, ok in targets
    ]
    L = [
        "# Performance",
        "",
        f"Generated by `python -m benchmarks` ({'quick' if res['quick'] else 'full'} run) on "
        f"{m['date']}: {m['cpu']}, {m['cores']} cores, Python {m['python']}, NumPy {m['numpy']}, "
        f"Pinocchio {m['pinocchio']}; BLAS: {', '.join(m['blas']) or 'unknown'}; load average "
        f"{m['load']} at the start. All figures below come from this one run; medians of "
        "repeats; plan times are wall times of `ImageSpaceRRT.plan` (results included).",
        "",
        "## Targets",
        "",
        "| target | measured | bound | met |",
        "|---|---|---|---|",
    ]
    L += [f"| {t} | {v} | {b} | {_met(ok)} |" for t, v, b, ok in targets]
    L += [
        "",
        "## The floor: the bare work of one law evaluation",
        "",
        "Called directly in a tight loop at one configuration of the symmetric scenario.",
        "",
        "| part | µs |",
        "|---|---|",
        f"| Pinocchio: CRBA (mass matrix and joint Jacobians), frame placements, two camera Jacobians | {f['pinocchio_us']:.1f} |",
        f"| vision: projection, exact moments and interaction matrix of both targets | {f['vision_us']:.1f} |",
        f"| the two pseudo-inverses of the law (SVD of J1 6x14 and of J_s 3x14) | {f['pseudo_inverses_us']:.1f} |",
        f"| **floor (all three)** | **{f['floor_us']:.1f}** |",
        f"| (not in the floor) the law as evaluated now: one compiled QR of [J1; I~_bm] | {f['law_map_us']:.1f} |",
        f"| (not in the floor) one whole `EyeInHandSystem.evaluate` | {f['system_evaluate_us']:.1f} |",
        "",
        "How one evaluation is computed: Pinocchio (CRBA with the joint Jacobians, frame "
        "placements, the camera Jacobians) in Python, everything after it in compiled kernels "
        "(numba, `reactionless/jit.py`): the momentum maps and generalized Jacobians "
        "(`robot/model.py`), every camera's projection, moments, features and interaction rows "
        "in one call (`vision/kernels.py`), `J1 = L_m J_g` and the law's QR pseudo-inverse with "
        "its conditioning guard (`servo/kernels.py`; the SVD fallback stays in LAPACK). The "
        "floor's vision is the library's, so it is compiled too.",
        "",
        f"Planner, symmetric scenario, 6 features, paper preset: **{p['per_evaluation_us_median']:.0f} "
        f"µs per law evaluation** ({ratio:.2f}x the floor), "
        f"{p['evaluations_per_iteration_median']:.2f} evaluations and "
        f"{p['per_iteration_us_median']:.0f} µs per iteration (medians over {len(p['runs'])} "
        f"seeds; wall time / evaluations, everything of the planner included). Default preset: "
        f"{d['per_evaluation_us_median']:.0f} µs per evaluation, "
        f"{d['evaluations_per_iteration_median']:.2f} evaluations and "
        f"{d['per_iteration_us_median']:.0f} µs per iteration.",
        "",
        "| preset (symmetric, 6 features) | plan time [s] | iterations | law evaluations / "
        "iteration | µs per evaluation | µs per iteration | successes |",
        "|---|---|---|---|---|---|---|",
    ]
    L += _plan_table({"paper": p, "default": d})[2:]
    st = res["startup"]
    L += [
        "",
        "## Start-up",
        "",
        f"`reactionless plan --max-iterations 1` in a fresh interpreter (imports, scenario, one "
        f"iteration, the plan file; no plotting code is imported without `--figures`): "
        f"**{st['median_s']:.2f} s** (median of {len(st['runs_s'])}; the compiled kernels loaded "
        "from numba's on-disk cache)"
        + (
            f"; the first run after installing, which compiles them: {st['cold_s']:.1f} s."
            if st.get("cold_s") is not None
            else "."
        ),
        "",
        "## Where an iteration goes (exclusive time per stage, one plan)",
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
        "## Table II rows, paper preset: medians over seeds",
        "",
    ]
    L += _plan_table(res["table_rows"])
    L += ["", "## Hard suite, each scenario's own preset: medians over seeds", ""]
    if res.get("hard_suite"):
        L += _plan_table(res["hard_suite"])
    else:
        L.append("Not measured in this run (`--hard-seeds 0` or `--quick`).")
    L += ["", f"This benchmark run took {res['runtime_s']:.0f} s.", ""]
    return "\n".join(L)


def ratio_only(seeds: int, quick: bool, js: str | None) -> int:
    """The ratio target alone (planner time per law evaluation / floor), from the same
    functions as the full run: ``floor`` and the ``symmetric:6`` Table II row."""
    res: dict = {"quick": quick, "machine": machine()}
    res["floor"] = floor(200 if quick else 3000)
    res["per_iteration"] = _summary(_plans("symmetric", 6, None, seeds, warm=not quick))
    f, p = res["floor"], res["per_iteration"]
    res["ratio"] = p["per_evaluation_us_median"] / f["floor_us"]
    res["load_end"] = " / ".join(f"{x:.2f}" for x in os.getloadavg())
    if js:
        Path(js).write_text(json.dumps(res, indent=1))
    print(
        f"planner time per law evaluation / floor: {res['ratio']:.2f}x "
        f"({p['per_evaluation_us_median']:.0f} us / {f['floor_us']:.1f} us; symmetric, 6 "
        f"features, paper preset, {seeds} seeds; load {res['machine']['load']} at the start, "
        f"{res['load_end']} at the end)"
    )
    return 0


def hard_only(seeds: int, js: str | None) -> int:
    """The hard suite alone (``--hard``), measured as the full run measures it
    (:func:`hard_suite`): prints its table and the rows over the 2 s target."""
    res = {"machine": machine(), "hard_suite": hard_suite(seeds)}
    res["load_end"] = " / ".join(f"{x:.2f}" for x in os.getloadavg())
    if js:
        Path(js).write_text(json.dumps(res, indent=1))
    print("\n".join(_plan_table(res["hard_suite"])))
    over = {k: v["plan_time_s_median"] for k, v in res["hard_suite"].items()}
    over = {k: t for k, t in over.items() if t > 2.0}
    print(
        f"median <= 2 s on {len(res['hard_suite']) - len(over)} of {len(res['hard_suite'])} "
        f"scenarios ({seeds} seeds; load {res['machine']['load']} at the start, "
        f"{res['load_end']} at the end)"
        + ("; over: " + ", ".join(f"{k} {t:.2f} s" for k, t in over.items()) if over else "")
    )
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if "--peers" in argv:  # OMPL's planners beside ours (benchmarks/peers.py)
        from benchmarks.peers import main as peers

        return peers([a for a in argv if a != "--peers"])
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
    ap.add_argument("--seeds", type=int, default=20, help="seeds per target plan (default 20)")
    ap.add_argument(
        "--hard-seeds",
        type=int,
        default=3,
        help="seeds per hard-suite scenario (default 3; 0: not measured; quick runs: 0)",
    )
    ap.add_argument(
        "--ratio",
        action="store_true",
        help="only the ratio target: the floor and the symmetric 6-feature plan with the paper "
        "preset over --seeds seeds, measured as the full run measures them; prints the ratio, "
        "writes --json only when given and no Markdown",
    )
    ap.add_argument(
        "--hard",
        action="store_true",
        help="only the hard suite over --hard-seeds seeds, measured as the full run measures it; "
        "prints its table, writes --json only when given and no Markdown",
    )
    args = ap.parse_args(argv)
    q = args.quick
    if args.hard:
        return hard_only(1 if q else max(args.hard_seeds, 1), args.json)
    seeds = 1 if q else args.seeds
    if args.ratio:
        return ratio_only(seeds, q, args.json)
    hard_seeds = 0 if q else args.hard_seeds
    res = {"quick": q, "machine": machine()}
    t0 = time.perf_counter()
    steps = [
        ("floor", lambda: floor(200 if q else 3000)),
        ("table_rows", lambda: table_rows(seeds, warm=not q)),
        ("default_preset", lambda: default_preset(seeds, warm=not q)),
        ("startup", lambda: startup(1 if q else 5, cold=not q)),
        ("stages", stage_breakdown),
        (
            "tree_scaling",
            lambda: tree_scaling((200, 600) if q else (1000, 10000, 100000), 100 if q else 1000),
        ),
        ("memory", lambda: memory_per_node(300 if q else 20000)),
    ]
    if hard_seeds > 0:
        steps.append(("hard_suite", lambda: hard_suite(hard_seeds)))
    for name, fn in steps:
        t = time.perf_counter()
        res[name] = fn()
        print(f"{name}: {time.perf_counter() - t:.1f} s", file=sys.stderr)
    res["per_iteration"] = res["table_rows"]["symmetric:6"]
    res["runtime_s"] = time.perf_counter() - t0
    md = report(res)
    out = args.out or (None if q else str(ROOT / "docs" / "performance.md"))
    if out:  # the peers section (python -m benchmarks --peers) is kept
        from benchmarks.peers import keep_section

        Path(out).write_text(keep_section(md, out))
    js = args.json or (None if q else str(ROOT / "benchmarks" / "results.json"))
    if js:
        Path(js).write_text(json.dumps(res, indent=1))
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
