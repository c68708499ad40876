"""The `hard` scenario suite (issue 10): generate its files and measure it.

    python tools/hard_suite.py generate            # writes src/reactionless/scenarios/hard/*.toml
    python tools/hard_suite.py measure [--seeds 20] [--only NAME ...] [--preset P] [--json]

Every hard scenario is the built-in robot at home with the paper's 10 features (centroid, area
and corner 0 per camera); its desired image is what the cameras see at a desired joint
configuration, home plus the joint changes below (reachable by construction). ``measure`` runs
the direct reactionless servo once and the planner over seeds, verifies every plan in memory
(`reactionless verify`'s checks) and prints per scenario: the direct-servo outcome, verified
successes, median iterations and wall time, min mu over the verified plans.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "src" / "reactionless" / "scenarios" / "hard"
HOME = [0.0, math.pi / 6, 0.0, math.pi / 6, 0.0, math.pi / 6, 0.0] * 2
R = math.radians


def _roll(deg: float, both: bool) -> list[float]:
    """Roll about the optical axis (joint 7) with an approach of arm 1 (joints 1, 2, 4); with
    ``both`` camera 2 rolls the other way while arm 2 moves too."""
    d = [0.0] * 14
    d[6], d[1], d[3], d[0] = R(deg), 0.05, -0.05, 0.03
    if both:
        d[13], d[8], d[10], d[7] = -R(deg), -0.03, 0.03, 0.02
    return d


#: name -> (nature, description, joint changes from home [rad], arm 1 then arm 2)
SUITE: dict[str, tuple[str, str, list[float]]] = {
    **{
        f"roll{deg}-one": (
            "roll",
            f"Camera 1 rolls {deg} deg about its optical axis while arm 1 approaches; "
            "camera 2 keeps its image",
            _roll(deg, False),
        )
        for deg in (15, 30, 60, 90)
    },
    **{
        f"roll{deg}-both": (
            "roll",
            f"Both cameras roll {deg} deg about their optical axes in opposite senses, "
            "with translation of both targets",
            _roll(deg, True),
        )
        for deg in (15, 30, 60, 90)
    },
    "border-right": (
        "border",
        "Target 2 ends near the right border (u = 505 px) and 15 % smaller in side while "
        "target 1 moves little: large unsymmetric motions near the border",
        [
            0.0061,
            0.4764,
            -0.0028,
            -0.9151,
            0.0182,
            0.4737,
            -0.0042,
            -0.0071,
            -0.3352,
            -0.0157,
            0.6907,
            0.0151,
            -0.3308,
            -0.0107,
        ],
    ),
    "border-both": (
        "border",
        "Both targets end near the right border (centroids u = 522 and 482 px, a corner of "
        "target 1 3 px from the border), target 1 at 83 % of its area: unsymmetric motions "
        "near the border (random joint changes up to 0.07 rad)",
        [
            -0.0036,
            -0.0679,
            -0.0059,
            -0.0472,
            -0.0323,
            0.0409,
            -0.0442,
            0.0164,
            -0.0131,
            -0.0115,
            0.0444,
            -0.0475,
            0.0593,
            0.0551,
        ],
    ),
    "depth-opposite": (
        "depth",
        "Target 1 recedes (area -38 %) and moves up-left while target 2 approaches (+11 %) "
        "and moves down: depth change with translation",
        [
            0.0514,
            -0.4158,
            0.0049,
            0.7918,
            0.0159,
            -0.4154,
            0.0035,
            0.039,
            0.4413,
            0.0068,
            -0.867,
            0.0083,
            0.4527,
            -0.011,
        ],
    ),
    "depth-recede": (
        "depth",
        "Target 1 recedes (area -34 %), target 2 approaches (+17 %) and moves down-right: "
        "depth change with translation; the straight servo path crosses mu < mu_min",
        [
            0.0192,
            -0.373,
            0.0108,
            0.7392,
            0.0116,
            -0.395,
            0.0176,
            0.0326,
            0.3955,
            -0.0107,
            -0.7524,
            0.0133,
            0.3964,
            0.0082,
        ],
    ),
    "mu-wall": (
        "singular straight path",
        "Random joint changes (up to 0.08 rad): target 1 grows 20 %, target 2 shrinks 16 %; "
        "the straight servo path crosses mu < mu_min",
        [
            -0.0543,
            0.0752,
            0.0026,
            -0.0615,
            0.0198,
            0.0443,
            0.0181,
            0.0668,
            -0.0737,
            0.0046,
            -0.0065,
            -0.07,
            0.0226,
            0.0564,
        ],
    ),
    "mu-wall-depth": (
        "singular straight path",
        "Target 2 recedes (area -19 %) and moves up, target 1 moves right: the straight "
        "servo path crosses mu < mu_min and the last pixels run along mu = mu_min",
        [
            -0.0143,
            0.1586,
            0.0189,
            -0.3658,
            0.006,
            0.1844,
            -0.0187,
            -0.0267,
            -0.2109,
            0.0094,
            0.3985,
            -0.021,
            -0.2014,
            0.0102,
        ],
    ),
    "random-joints": (
        "random",
        "Random joint changes (up to 0.08 rad) with 10 features: the direct servo breaks the "
        "singularity bound",
        [
            -0.0478,
            0.0781,
            0.0413,
            -0.0224,
            0.0226,
            -0.019,
            -0.019,
            0.0006,
            -0.0773,
            -0.001,
            0.0755,
            -0.0343,
            0.0397,
            -0.0092,
        ],
    ),
}

HEADER = """# reactionless scenario (format 1), suite "hard" (docs/hard.md). Generated by
# tools/hard_suite.py generate: edit the suite there.
name = "{name}"
nature = "{nature}"
description = "{description}"
"""

DESIRED = """[desired]
# The desired image is what the cameras see at these joint angles (home plus the changes in
# tools/hard_suite.py), with the base where zero momentum puts it: reachable by construction.
joint_positions = [{joints}]

[planner]                   # any PlannerOptions field; the rest keep the preset's values
preset = "default"          # docs/planner.md, "Presets"
"""


#: Suffix of the orientation-set variant of each scenario (same goal, other features).
ORIENTATION = "-orientation"
ORIENTATION_FEATURES = '["centroid", "area", "orientation"]'
FEATURES_10 = """[features]
count = 10                  # 6: centroid + area per camera; 10: plus one corner per camera
corner = 0                  # target corner used by the 10-feature vector

"""


def scenario_text(name: str) -> str:
    """The scenario file of ``name``: a key of :data:`SUITE` (the paper's 10 features), or
    that key plus :data:`ORIENTATION` (each camera ``["centroid", "area", "orientation"]``,
    8 features, the same desired joint configuration)."""
    orientation = name.endswith(ORIENTATION)
    key = name.removesuffix(ORIENTATION)
    nature, description, delta = SUITE[key]
    base = (ROOT / "src" / "reactionless" / "scenarios" / "symmetric.toml").read_text()
    body = base[base.index("[robot]") : base.index("[desired]")]
    old = body[body.index("[features]") : body.index("# One [[cameras]]")]
    if orientation:
        description += "; orientation features (centroid, area, alpha per camera)"
        body = body.replace(old, "")
        lines = body.split("\n")
        body = "\n".join(
            ln + (f"\nfeatures = {ORIENTATION_FEATURES}" if ln.startswith("frame = ") else "")
            for ln in lines
        )
        assert body.count("features = [") == 2, body
    else:
        body = body.replace(old, FEATURES_10)
    joints = ", ".join(repr(round(h + d, 12)) for h, d in zip(HOME, delta, strict=True))
    return (
        HEADER.format(name=name, nature=nature, description=description)
        + "\n"
        + body
        + DESIRED.format(joints=joints)
    )


def names() -> list[str]:
    """Every scenario of the suite: the 10-feature ones, then their orientation variants."""
    return [*SUITE, *(k + ORIENTATION for k in SUITE)]


def generate() -> list[Path]:
    OUT.mkdir(parents=True, exist_ok=True)
    written = []
    for name in names():
        p = OUT / f"{name}.toml"
        p.write_text(scenario_text(name))
        written.append(p)
    return written


def measure(name: str, seeds: range, preset: str | None, budget: int | None = None) -> dict:
    from dataclasses import replace

    from reactionless.planfile import PlanFile
    from reactionless.planner import DirectServo, ImageSpaceRRT, PlannerOptions
    from reactionless.scenario import load_scenario
    from reactionless.verify import verify_plan

    sc = load_scenario(str(OUT / f"{name}.toml"))
    opts = sc.options
    if preset is not None:
        opts = PlannerOptions.from_dict(
            {k: v for k, v in sc.data["planner"].items() if k != "preset"}, preset=preset
        )
    if budget is not None:  # an iteration budget, no wall clock (as campaigns/hard.toml)
        opts = replace(opts, max_iterations=budget, time_limit=math.inf)
    system = sc.system()
    direct = DirectServo(system, replace(opts)).run(sc.q_init, sc.desired_features)
    runs = []
    for seed in seeds:
        t0 = time.perf_counter()
        res = ImageSpaceRRT(system, opts).plan(sc.q_init, sc.desired_features, seed=seed)
        wall = time.perf_counter() - t0
        verdict = verify_plan(PlanFile.from_result(res, sc.robot, sc.mounts, opts))
        ok = res.outcome.status == "success" and verdict.passed
        drift = [c.value for c in verdict.checks if c.name == "executed_attitude_drift"]
        runs.append(
            {
                "seed": seed,
                "verified": bool(ok),
                "iterations": res.stats.iterations,
                "law_evaluations": res.stats.law_evaluations,
                "settle_steps": res.stats.settle_steps,
                "executed_drift": drift[0] if drift else math.nan,
                "failed": [c.name for c in verdict.checks if not c.passed],
                "reason": res.outcome.reason,
                "nodes": res.stats.nodes,
                "wall_s": wall,
                "min_mu": res.stats.min_mu,
                "best_distance": res.stats.best_distance,
                "rejections": res.stats.rejections,
            }
        )
    good = [r for r in runs if r["verified"]]
    return {
        "scenario": name,
        "preset": opts.preset,
        "direct": f"{direct.outcome.status}: {direct.outcome.reason}",
        "direct_best_distance": direct.stats.best_distance,
        "verified": len(good),
        "runs": len(runs),
        "median_iterations": statistics.median(r["iterations"] for r in runs),
        "median_law_evaluations": statistics.median(r["law_evaluations"] for r in runs),
        "median_wall_s": statistics.median(r["wall_s"] for r in runs),
        "max_drift": max((r["executed_drift"] for r in good), default=math.nan),
        "min_mu": min((r["min_mu"] for r in good), default=math.nan),
        "per_seed": runs,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("generate", help="write the scenario files")
    m = sub.add_parser("measure", help="direct servo + planner over seeds, verified")
    m.add_argument("--seeds", type=int, default=20)
    m.add_argument("--first-seed", type=int, default=0)
    m.add_argument("--only", nargs="*", default=None)
    m.add_argument("--preset", default=None)
    m.add_argument("--json", action="store_true")
    m.add_argument("--budget", type=int, default=None, help="max_iterations, no time limit")
    a = ap.parse_args(argv)
    if a.cmd == "generate":
        for p in generate():
            print(f"wrote {p.relative_to(ROOT)}")
        return 0
    np.seterr(all="ignore")
    for name in a.only or names():
        row = measure(name, range(a.first_seed, a.first_seed + a.seeds), a.preset, a.budget)
        if a.json:
            print(json.dumps(row), flush=True)
        else:
            print(
                f"{name:16s} {row['preset']:8s} verified {row['verified']}/{row['runs']}  "
                f"median it {row['median_iterations']:.0f}  "
                f"evals {row['median_law_evaluations']:.0f}  "
                f"median t {row['median_wall_s']:.2f} s  "
                f"max drift {row['max_drift']:.2g}  "
                f"min mu {row['min_mu']:.3g}  direct: {row['direct']}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
