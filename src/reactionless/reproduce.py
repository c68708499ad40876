"""``reactionless reproduce``: Table II over many seeds, the ablations of Section V-B, the
direct-servoing baseline, the feature-update comparison and the executed base reaction.

Every run is re-checked by the ``verify`` logic (in memory); a run that fails verification
counts as a failure. Runs go to parallel processes; results are written as ``runs.csv`` (one row
per run), ``table.md`` / ``results.md`` (tables), ``results.json`` and PNG figures.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

__all__ = ["ROWS", "PAPER", "Job", "make_jobs", "run_job", "run_all", "aggregate"]

#: The five Table II rows: (scenario, features).
ROWS = (
    ("symmetric", 6),
    ("symmetric", 10),
    ("moderately-unsymmetric", 6),
    ("moderately-unsymmetric", 10),
    ("extremely-unsymmetric", 6),
)
#: Table II of the paper: nodes, total base reaction [rad], final joint velocity per arm
#: [rad/s], final error per camera [px].
PAPER = {
    ("symmetric", 6): (1515, 1.71e-17, (9.96e-06, 1.09e-05), (0.8815, 0.4791)),
    ("symmetric", 10): (1572, 1.21e-13, (1.88e-05, 1.80e-05), (0.8739, 0.4904)),
    ("moderately-unsymmetric", 6): (1549, 5.92e-17, (1.29e-05, 9.41e-06), (0.8473, 0.5391)),
    ("moderately-unsymmetric", 10): (1576, 6.42e-15, (2.05e-05, 1.57e-05), (0.8534, 0.5241)),
    ("extremely-unsymmetric", 6): (1694, 9.48e-17, (9.83e-06, 7.22e-06), (0.9203, 0.3923)),
}
SINGULAR_SCENARIO = ("near-singularity", 10)
DIRECT_FAILS = (("edge-of-view", 6), ("near-singularity", 10))
#: Substeps of the executed-drift remedy (planner option ``substeps``).
REMEDY_SUBSTEPS = 4
#: Velocities below this count as zero for sign reversals [rad/s, scaled px/s].
DEADBAND = 1e-4


@dataclass(frozen=True)
class Job:
    """One run: an experiment tag, a scenario row, a seed and option overrides."""

    experiment: str
    scenario: str
    features: int
    seed: int
    overrides: tuple[tuple[str, Any], ...] = ()
    kind: str = "rrt"  # "rrt" | "direct"
    profiles: bool = False  # keep the velocity profiles (for figures)

    def as_dict(self) -> dict[str, Any]:
        return {
            "experiment": self.experiment,
            "scenario": self.scenario,
            "features": self.features,
            "seed": self.seed,
            "overrides": dict(self.overrides),
            "kind": self.kind,
            "profiles": self.profiles,
        }


def make_jobs(seeds: int, rows: Sequence[tuple[str, int]] = ROWS, extras: bool = True) -> list[Job]:
    """Every run of a reproduction with ``seeds`` seeds per row. ``rows`` restricts the Table II
    rows; ``extras`` adds the singularity ablation and the scenarios where direct servoing fails."""
    jobs: list[Job] = []
    for s in range(seeds):
        for name, nf in rows:
            prof = s == 0 and (name, nf) == rows[0]
            jobs.append(Job("table", name, nf, s, profiles=prof))
            jobs.append(
                Job("no_direction", name, nf, s, (("direction_criterion", False),), profiles=prof)
            )
            jobs.append(Job("integrated", name, nf, s, (("feature_update", "integrated"),)))
            jobs.append(Job("remedy", name, nf, s, (("substeps", REMEDY_SUBSTEPS),)))
        if extras:
            name, nf = SINGULAR_SCENARIO
            jobs.append(Job("singularity_on", name, nf, s, profiles=s == 0))
            jobs.append(Job("singularity_off", name, nf, s, (("mu_min", 0.0),), profiles=s == 0))
    for name, nf in (*rows, *(DIRECT_FAILS if extras else ())):
        jobs.append(Job("direct", name, nf, 0, kind="direct", profiles=(name, nf) in DIRECT_FAILS))
        if (name, nf) == SINGULAR_SCENARIO:
            jobs.append(
                Job(
                    "direct_unbounded",
                    name,
                    nf,
                    0,
                    (("mu_min", 0.0),),
                    kind="direct",
                    profiles=True,
                )
            )
    if extras:
        for name, nf in DIRECT_FAILS:
            if (name, nf) != SINGULAR_SCENARIO:
                for s in range(seeds):
                    jobs.append(Job("planner_vs_direct", name, nf, s, profiles=s == 0))
    return jobs


def _one_thread() -> None:
    """Worker initialiser: one BLAS thread, and Ctrl-C left to the parent (a terminal sends it
    to the whole process group; the parent stops submitting and lets running jobs finish)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the parent's handler: terminate() kills
    for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(k, "1")
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:
        pass


def run_job(job: dict[str, Any]) -> dict[str, Any]:
    """Run one job (a :meth:`Job.as_dict`) and return its row (plain data, picklable)."""
    from reactionless.metrics import plan_summary, smoothness
    from reactionless.planfile import PlanFile
    from reactionless.planner import DirectServo, ImageSpaceRRT
    from reactionless.scenario import load_scenario
    from reactionless.verify import verify_plan

    sc = load_scenario(job["scenario"], features=job["features"])
    opts = replace(sc.options, **job["overrides"])
    system = sc.system()
    if job["kind"] == "direct":
        res = DirectServo(system, opts).run(sc.q_init, sc.desired_features)
    else:
        res = ImageSpaceRRT(system, opts).plan(sc.q_init, sc.desired_features, seed=job["seed"])
    pf = PlanFile.from_result(res, sc.robot, sc.mounts, opts)
    verdict = verify_plan(pf)
    checks: dict[str, list[float]] = {}
    for c in verdict.checks:
        checks.setdefault(c.name, []).append(c.value)
    summ = plan_summary(res, sc.robot.arm_joints, len(sc.mounts))
    tr = res.trajectory
    end = max(2, tr.settle_from)  # smoothness of the planned part, before settling
    k = system.per_camera
    sj = smoothness(tr.joint_velocities[:end], tr.dt, DEADBAND)
    sf = smoothness((tr.feature_velocities * res.feature_scale)[:end, :k], tr.dt, DEADBAND)
    row = {
        "experiment": job["experiment"],
        "kind": job["kind"],
        "scenario": job["scenario"],
        "features": job["features"],
        "seed": job["seed"],
        "options": json.dumps(job["overrides"], sort_keys=True),
        "status": res.outcome.status,
        "reason": res.outcome.reason,
        "verified": verdict.passed,
        "solved": bool(res.success and verdict.passed),
        "failed_checks": ",".join(sorted({c.name for c in verdict.checks if not c.passed})),
        "iterations": res.stats.iterations,
        "nodes": res.stats.nodes,
        "path_nodes": summ["path_nodes"],
        "wall_time_s": res.stats.wall_time_s,
        "total_base_reaction_rad": summ["total_base_reaction_rad"],
        "executed_attitude_drift_rad": max(checks.get("executed_attitude_drift", [math.nan])),
        "final_joint_velocity_arm1": summ["final_joint_velocity_norm"][0],
        "final_joint_velocity_arm2": summ["final_joint_velocity_norm"][1],
        "final_error_cam1_px": summ["final_feature_error_px"][0],
        "final_error_cam2_px": summ["final_feature_error_px"][1],
        "executed_final_error_cam1_px": checks.get("executed_final_error", [math.nan, math.nan])[0],
        "executed_final_error_cam2_px": checks.get("executed_final_error", [math.nan, math.nan])[1],
        "min_mu": float(tr.mu.min()),
        "peak_joint_velocity_norm": float(np.linalg.norm(tr.joint_velocities, axis=1).max()),
        "max_feature_drift": res.stats.max_feature_drift,
        "joint_rms_acceleration": sj["rms_acceleration"],
        "joint_reversals": sj["reversals_per_channel"],
        "feature_rms_acceleration": sf["rms_acceleration"],
        "feature_reversals": sf["reversals_per_channel"],
        **{f"rejected_{c}": n for c, n in res.stats.rejections.items()},
    }
    if job["profiles"]:
        corners = [
            [o.corners_px.tolist() for o in system.observe(sc.robot.camera_poses(q))] for q in tr.q
        ]
        row["_profiles"] = {
            "time": tr.time.tolist(),
            "joint_velocities": tr.joint_velocities.tolist(),
            "feature_velocities": (tr.feature_velocities * res.feature_scale).tolist(),
            "mu": tr.mu.tolist(),
            "corners_px": corners,
            "settle_from": tr.settle_from,
            "desired": sc.desired_features.tolist(),
            "image": [[m.camera.width, m.camera.height] for m in sc.mounts],
            "outcome": f"{res.outcome.status}: {res.outcome.reason}",
        }
    return row


def run_all(
    jobs: Sequence[Job],
    workers: int,
    progress: Callable[[int, int], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> list[dict[str, Any]]:
    """Run jobs on ``workers`` processes; returns the rows done, in job order. When
    ``should_stop()`` turns true the workers are terminated at once (runs in progress are
    dropped, finished ones kept)."""
    import multiprocessing as mp

    rows: dict[int, dict] = {}
    pool = mp.get_context().Pool(max(1, workers), initializer=_one_thread)
    try:
        pending = {i: pool.apply_async(run_job, (j.as_dict(),)) for i, j in enumerate(jobs)}
        while pending:
            if should_stop is not None and should_stop():
                pool.terminate()
                break
            done = [i for i, r in pending.items() if r.ready()]
            for i in done:
                rows[i] = pending.pop(i).get()
                if progress:
                    progress(len(rows), len(jobs))
            if not done:
                time.sleep(0.05)
        else:
            pool.close()
    finally:
        pool.terminate()
        pool.join()
    return [rows[i] for i in sorted(rows)]


# -- aggregation ----------------------------------------------------------------------------------
def _med(xs):
    xs = [x for x in xs if x is not None and not (isinstance(x, float) and math.isnan(x))]
    return float(np.median(xs)) if xs else math.nan


def _rng(xs):
    xs = [x for x in xs if not (isinstance(x, float) and math.isnan(x))]
    return (float(min(xs)), float(max(xs))) if xs else (math.nan, math.nan)


def aggregate(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Medians, ranges and success rates per experiment and row (the ``--json`` object)."""
    by: dict[tuple, list[dict]] = {}
    for r in rows:
        by.setdefault((r["experiment"], r["scenario"], r["features"]), []).append(r)

    def stats(group: list[dict]) -> dict[str, Any]:
        ok = [r for r in group if r["solved"]]
        g = ok or group
        return {
            "runs": len(group),
            "success_rate": len(ok) / len(group),
            "nodes_median": _med([r["nodes"] for r in g]),
            "nodes_range": _rng([r["nodes"] for r in g]),
            "iterations_median": _med([r["iterations"] for r in g]),
            "wall_time_s_median": _med([r["wall_time_s"] for r in g]),
            "total_base_reaction_max_rad": max(r["total_base_reaction_rad"] for r in g),
            "total_base_reaction_median_rad": _med([r["total_base_reaction_rad"] for r in g]),
            "final_error_px_median": [
                _med([r["final_error_cam1_px"] for r in g]),
                _med([r["final_error_cam2_px"] for r in g]),
            ],
            "final_error_px_range": [
                _rng([r["final_error_cam1_px"] for r in g]),
                _rng([r["final_error_cam2_px"] for r in g]),
            ],
            "final_joint_velocity_norm_median": [
                _med([r["final_joint_velocity_arm1"] for r in g]),
                _med([r["final_joint_velocity_arm2"] for r in g]),
            ],
            "final_joint_velocity_norm_range": [
                _rng([r["final_joint_velocity_arm1"] for r in g]),
                _rng([r["final_joint_velocity_arm2"] for r in g]),
            ],
            "executed_attitude_drift_max_rad": max(r["executed_attitude_drift_rad"] for r in g),
            "executed_attitude_drift_median_rad": _med(
                [r["executed_attitude_drift_rad"] for r in g]
            ),
            "executed_final_error_px_median": [
                _med([r["executed_final_error_cam1_px"] for r in g]),
                _med([r["executed_final_error_cam2_px"] for r in g]),
            ],
            "min_mu_median": _med([r["min_mu"] for r in g]),
            "min_mu_min": min(r["min_mu"] for r in g),
            "peak_joint_velocity_norm_median": _med([r["peak_joint_velocity_norm"] for r in g]),
            "peak_joint_velocity_norm_max": max(r["peak_joint_velocity_norm"] for r in g),
            "max_feature_drift_median": _med([r["max_feature_drift"] for r in g]),
            "joint_rms_acceleration_median": _med([r["joint_rms_acceleration"] for r in g]),
            "joint_reversals_median": _med([r["joint_reversals"] for r in g]),
            "feature_rms_acceleration_median": _med([r["feature_rms_acceleration"] for r in g]),
            "feature_reversals_median": _med([r["feature_reversals"] for r in g]),
            "reasons": sorted({r["reason"] for r in group if not r["solved"]}),
            "failed_checks": sorted(
                {c for r in group if not r["solved"] for c in r["failed_checks"].split(",") if c}
            ),
            "executed_attitude_drift_range_rad": _rng(
                [r["executed_attitude_drift_rad"] for r in group]
            ),
            "reached_goal_rate": sum(r["status"] == "success" for r in group) / len(group),
        }

    out: dict[str, Any] = {
        "rows": [],
        "ablations": {},
        "baseline": [],
        "feature_update": [],
        "executed": [],
    }
    for name, nf in ROWS:
        g = by.get(("table", name, nf))
        if not g:
            continue
        st = stats(g)
        st.update({"nature": name, "features": nf})
        out["rows"].append(st)
        for exp, key in (
            ("no_direction", "direction"),
            ("integrated", "feature_update"),
            ("remedy", "executed"),
        ):
            g2 = by.get((exp, name, nf))
            if g2:
                entry = (
                    {"nature": name, "features": nf, "with": st, "without": stats(g2)}
                    if key == "direction"
                    else {"nature": name, "features": nf, "measured": st, "integrated": stats(g2)}
                    if key == "feature_update"
                    else {"nature": name, "features": nf, "default": st, "remedy": stats(g2)}
                )
                if key == "direction":
                    out["ablations"].setdefault("direction_criterion", []).append(entry)
                elif key == "feature_update":
                    out["feature_update"].append(entry)
                else:
                    out["executed"].append(entry)
    name, nf = SINGULAR_SCENARIO
    on, off = by.get(("singularity_on", name, nf)), by.get(("singularity_off", name, nf))
    if on and off:
        out["ablations"]["singularity"] = {
            "scenario": name,
            "features": nf,
            "with_bound": stats(on),
            "without_bound": stats(off),
        }
    for exp in ("direct", "direct_unbounded"):
        for r in rows:
            if r["experiment"] == exp:
                out["baseline"].append(
                    {
                        "experiment": exp,
                        "scenario": r["scenario"],
                        "features": r["features"],
                        "reached_goal": r["solved"],
                        "status": r["status"],
                        "reason": r["reason"],
                        "min_mu": r["min_mu"],
                        "peak_joint_velocity_norm": r["peak_joint_velocity_norm"],
                    }
                )
    for name, nf in DIRECT_FAILS:
        g = by.get(("planner_vs_direct", name, nf)) or by.get(("singularity_on", name, nf))
        if g:
            st = stats(g)
            out.setdefault("planner_where_direct_fails", []).append(
                {"scenario": name, "features": nf, "planner": st}
            )
    return out
