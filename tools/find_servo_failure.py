"""Seeded search for a scenario where the direct servo clearly fails and the planner does not.

Run ``python tools/find_servo_failure.py`` (``--help`` for the knobs). Candidates are the
``symmetric`` scenario with random joint offsets: the start ``home + U(-a_init, a_init)`` per
joint, the goal ``start + U(-a_goal, a_goal)``; candidate ``k`` is goal ``j = k % goals`` of start
``i = k // goals``, drawn from ``numpy.random.default_rng([seed, i])`` and
``default_rng([seed, i, j])``. A candidate is kept when

1. the scenario loads (start and goal fully in view, start above the singularity bound) and a
   target corner is within ``--border`` px (40) of its image border at the start;
2. the direct servo (``reactionless servo``) fails on the field of view early and clearly: the
   scaled feature error left at the failure is at least ``--left`` (0.15) of the initial one and
   at least ``--far`` px (25) in some camera;
3. the planner (``reactionless plan``) succeeds and its plan passes ``verify`` for every seed in
   ``--plan-seeds`` (screening: 0-2).

Status (no scenario shipped yet): with the defaults, candidates 51, 1295, 1608 and 1925 pass
steps 1-2 (candidate 51: field of view at t = 4.1 s, 31.9 / 27.5 px left of 163.7 / 140.9 px),
but the planner exhausts its 20000 iterations on 51 (seeds 0, 1), 1295 and 1925 (seed 0): in
all of them a goal corner lies 2.7-6 px inside the border, and the planner cannot approach it
either. Stricter criteria found nothing: among the first 2000 candidates no field-of-view
failure leaves more than 0.21 of the error. What the 6 features leave free (image rotation,
perspective) moves little on this robot (an idle arm's camera corners drift by at most ~7 px
while the other arm servos), so the servo leaves the view only where a corner runs close to the
border. Goals that ask 10 features for a large image rotation fail at once, but on the
singularity bound in the continuous limit (dt = 0.01 s), and the planner failed on the one
tried (0.6 rad, seed 0).

Each kept candidate is printed as one JSON line (numbers rounded as the scenario file would hold
them); ``--write FILE`` writes the first one as a scenario file. Library code only: the numbers
are those ``reactionless servo`` / ``plan`` / ``verify`` give for the written file.
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from reactionless.errors import ScenarioError
from reactionless.planfile import PlanFile
from reactionless.planner import DirectServo, ImageSpaceRRT
from reactionless.robot import DUAL_ARM_HOME_ARM
from reactionless.scenario import Scenario, scenario_from_dict, scenario_text
from reactionless.verify import verify_plan

HOME = np.array(DUAL_ARM_HOME_ARM * 2)
DIGITS = 4  # joint offsets as written in the scenario file [rad]


def candidate(base: dict, seed: int, k: int, a_init: float, a_goal: float, goals: int) -> dict:
    """Scenario data of candidate ``k`` (start ``k // goals``, its goal ``k % goals``): start and
    goal joint angles rounded to ``DIGITS``."""
    i, j = divmod(k, goals)
    d_init = np.round(np.random.default_rng([seed, i]).uniform(-a_init, a_init, HOME.size), DIGITS)
    d_goal = np.random.default_rng([seed, i, j]).uniform(-a_goal, a_goal, HOME.size)
    data = copy.deepcopy(base)
    data["initial"]["joint_positions"] = (HOME + d_init).tolist()
    data["desired"]["joint_positions"] = (HOME + np.round(d_init + d_goal, DIGITS)).tolist()
    return data


def border_distance(sc: Scenario) -> float:
    """Smallest distance [px] of a target corner to its image border at the start."""
    obs = sc.system().observe(sc.robot.camera_poses(sc.q_init))
    d = []
    for m, o in zip(sc.mounts, obs, strict=True):
        uv = o.corners_px
        d.append(min(uv[:, 0].min() + 0.5, m.camera.width - 0.5 - uv[:, 0].max()))
        d.append(min(uv[:, 1].min() + 0.5, m.camera.height - 0.5 - uv[:, 1].max()))
    return float(min(d))


def servo_failure(sc: Scenario) -> dict[str, Any]:
    """Run the direct servo; how it ended, when, and how far from the goal [px]."""
    res = DirectServo(sc.system(), sc.options).run(sc.q_init, sc.desired_features)
    tr, S = res.trajectory, res.feature_scale
    e = (tr.features - sc.desired_features) * S
    n = len(sc.mounts)
    k = e.shape[1] // n
    per_cam = np.linalg.norm(e.reshape(len(e), n, k), axis=2)  # (samples, cameras)
    total = np.linalg.norm(e, axis=1)
    return {
        "status": res.outcome.status,
        "reason": res.outcome.reason,
        "t_end_s": float(tr.time[-1]),
        "error0_px": per_cam[0].round(1).tolist(),
        "error_end_px": per_cam[-1].round(1).tolist(),
        "left": float(total[-1] / total[0]),
    }


def plan_verified(sc: Scenario, seed: int) -> dict[str, Any]:
    """Plan with ``seed`` and verify the plan file it would write (in memory)."""
    res = ImageSpaceRRT(sc.system(), sc.options).plan(sc.q_init, sc.desired_features, seed=seed)
    verdict = verify_plan(PlanFile.from_result(res, sc.robot, sc.mounts, sc.options))
    return {
        "seed": seed,
        "status": res.outcome.status,
        "verified": verdict.passed,
        "failed_checks": [c.name for c in verdict.checks if not c.passed],
        "iterations": res.stats.iterations,
        "rejections": {c: n for c, n in res.stats.rejections.items() if n},
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--seed", type=int, default=0, help="search seed (default 0)")
    ap.add_argument("--candidates", type=int, default=2000, help="candidates to try (2000)")
    ap.add_argument("--a-init", type=float, default=0.05, help="start offset bound [rad] (0.05)")
    ap.add_argument("--a-goal", type=float, default=0.06, help="goal offset bound [rad] (0.06)")
    ap.add_argument("--goals", type=int, default=20, help="goals per start (20)")
    ap.add_argument(
        "--border", type=float, default=40.0, help="a start corner within this of the border [px]"
    )
    ap.add_argument("--left", type=float, default=0.15, help="error fraction left (0.15)")
    ap.add_argument("--far", type=float, default=25.0, help="px from the goal at failure (25)")
    ap.add_argument("--plan-seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--stop", type=int, default=1, help="stop after this many finds (1)")
    ap.add_argument("--write", metavar="TOML", help="write the first find as a scenario file")
    args = ap.parse_args(argv)

    base = tomllib.loads(scenario_text("symmetric")[0])
    found = 0
    bad_start = -1
    for k in range(args.candidates):
        if k // args.goals == bad_start:
            continue
        data = candidate(base, args.seed, k, args.a_init, args.a_goal, args.goals)
        try:
            sc = scenario_from_dict(data, f"candidate {k}")
        except ScenarioError as exc:
            if "initial" in str(exc).split(": ")[1]:
                bad_start = k // args.goals
            continue
        if border_distance(sc) > args.border:
            bad_start = k // args.goals
            continue
        servo = servo_failure(sc)
        if not (
            servo["status"] == "failure"
            and servo["reason"].startswith("field of view")
            and servo["left"] >= args.left
            and max(servo["error_end_px"]) >= args.far
        ):
            continue
        print(json.dumps({"k": k, "servo": servo}), file=sys.stderr, flush=True)
        plans = []
        for seed in args.plan_seeds:
            plans.append(plan_verified(sc, seed))
            if not (plans[-1]["status"] == "success" and plans[-1]["verified"]):
                break
        ok = all(p["status"] == "success" and p["verified"] for p in plans)
        row = {
            "k": k,
            "ok": ok,
            "initial": data["initial"]["joint_positions"],
            "desired": data["desired"]["joint_positions"],
            "servo": servo,
            "plans": plans,
        }
        print(json.dumps(row), flush=True)
        if ok:
            found += 1
            if args.write and found == 1:
                Path(args.write).write_text(to_toml(data))
                print(f"wrote {args.write}", file=sys.stderr)
            if found >= args.stop:
                break
    return 0 if found else 1


def to_toml(data: dict) -> str:
    """The symmetric scenario's text with this candidate's start and goal joint angles."""
    text = scenario_text("symmetric")[0]
    out = []
    for line in text.splitlines():
        key = line.split("=", 1)[0].strip()
        if key == "joint_positions" and not any("[desired]" in o for o in out):
            line = f"joint_positions = {_list(data['initial']['joint_positions'])}"
        elif key == "joint_positions":
            line = f"joint_positions = {_list(data['desired']['joint_positions'])}"
        out.append(line)
    return "\n".join(out) + "\n"


def _list(v: list[float]) -> str:
    return "[" + ", ".join(f"{x:.12g}" for x in v) + "]"


if __name__ == "__main__":
    sys.exit(main())
