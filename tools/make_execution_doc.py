"""Write docs/execution.md: fly the five Table II rows on the physical robot and tabulate.

For each row (scenario ``<name>-physical``, its feature count, planner seed 0) the plan is made
with the library (as ``reactionless plan`` does) and flown four ways:

- ``kinematic``: perfect tracking of the joint reference (what the reference itself does to the
  base), 1 Hz images (drift only);
- ``mujoco``, open loop, noise-free images;
- ``mujoco``, open loop, 0.5 px measurement noise;
- ``mujoco``, closed loop, 0.5 px measurement noise;

with every other option at its default (1 kHz control, 30 Hz images). The numbers go to
``docs/execution_results.json`` and the tables into docs/execution.md.

    python tools/make_execution_doc.py [--workers 2]        # ~1 h on two loaded cores
    python tools/make_execution_doc.py --from-results        # rewrite the doc from the JSON
    python tools/make_execution_doc.py --flights open_noise  # re-fly some, keep the others
    python tools/make_execution_doc.py --from-results --monte-carlo montecarlo.csv
        # the Monte Carlo section from `reactionless campaign .../montecarlo.toml` results
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from dataclasses import replace
from multiprocessing import Pool
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))
DOC = ROOT / "docs" / "execution.md"
RESULTS = ROOT / "docs" / "execution_results.json"
ROWS = (
    ("symmetric", 6),
    ("symmetric", 10),
    ("moderately-unsymmetric", 6),
    ("moderately-unsymmetric", 10),
    ("extremely-unsymmetric", 6),
)
FLIGHTS = {
    "kinematic": dict(engine="kinematic", camera_rate=1.0),
    "open": dict(engine="mujoco"),
    "open_noise": dict(engine="mujoco", noise=0.5),
    "closed_noise": dict(engine="mujoco", noise=0.5, closed_loop=True),
}


def plan_row(name: str, nf: int, folder: str) -> str:
    from reactionless.planfile import write_plan
    from reactionless.planner import ImageSpaceRRT
    from reactionless.scenario import load_scenario

    sc = load_scenario(f"{name}-physical", features=nf)
    opts = replace(sc.options, time_limit=math.inf)  # the iterations decide, not the load
    res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
    path = os.path.join(folder, f"{name}-{nf}.npz")
    write_plan(path, res, sc.robot, sc.mounts, opts, sc.data)
    return path


def fly(job: tuple[str, int, str, str]) -> tuple[str, int, str, dict]:
    name, nf, flight, path = job
    from reactionless.execute import simulate_execution
    from reactionless.execution import ExecutionOptions, execute_plan
    from reactionless.planfile import read_plan

    plan = read_plan(path)
    t0 = time.perf_counter()
    s = execute_plan(plan, ExecutionOptions(**FLIGHTS[flight])).summary()
    s["wall_time_s"] = time.perf_counter() - t0
    s.pop("peak_torque_nm", None)
    if flight == "kinematic":  # verify's re-simulation of the file, for comparison
        robot = plan.robot()
        a = plan.arrays
        ex = simulate_execution(
            robot,
            plan.configurations()[0],
            a["joint_velocities"],
            float(plan.meta["dt"]),
            8,
            a["joint_positions"],
            plan.joint_velocities_end(),
        )
        s["verify_drift_rad"] = ex.max_attitude_drift
        s["plan_samples"] = plan.n_samples
        s["interpolation"] = plan.interpolation
    return name, nf, flight, s


def run(workers: int, flights: list[str], results: dict) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        paths = {(n, f): plan_row(n, f, tmp) for n, f in ROWS}
        jobs = [(n, f, fl, paths[(n, f)]) for n, f in ROWS for fl in flights]
        with Pool(workers) as pool:
            for name, nf, flight, s in pool.imap_unordered(fly, jobs):
                results.setdefault(f"{name}/{nf}", {})[flight] = s
                print(
                    f"{name} {nf} {flight}: drift {s['attitude_drift_max_rad']:.3g} rad, "
                    f"final {list(s['final_error_px'].values())} px",
                    flush=True,
                )
    return results


def _e(x: float) -> str:
    return f"{x:.2e}"


def _px(d: dict) -> str:
    return " / ".join(f"{v:.3f}" for v in d.values())


def render(results: dict) -> str:
    lines = [HEADER]
    lines.append("## Open loop, noise-free images (targets: drift <= 1e-6 rad, error <= 1 px)\n")
    lines.append(
        "| row | samples | drift max [rad] | drift final [rad] | final error cam1 / cam2 [px] "
        "| peak torque / limit | tracking max [rad] | status |"
    )
    lines.append("|---|---:|---:|---:|---:|---:|---:|---|")
    for n, f in ROWS:
        r = results[f"{n}/{f}"]
        o, k = r["open"], r["kinematic"]
        lines.append(
            f"| {n}, {f} | {k['plan_samples']} | {_e(o['attitude_drift_max_rad'])} "
            f"| {_e(o['attitude_drift_final_rad'])} | {_px(o['final_error_px'])} "
            f"| {o['peak_torque_ratio']:.3f} | {_e(o['tracking_error_max_rad'])} | {o['status']} |"
        )
    lines.append("\n## Where the drift comes from\n")
    lines.append(DRIFT_TEXT)
    lines.append(
        "| row | mujoco (torques) [rad] | kinematic, the plan's Hermite at 1 kHz [rad] "
        "| verify's re-simulation of the file [rad] | images with a hidden corner |"
    )
    lines.append("|---|---:|---:|---:|---:|")
    for n, f in ROWS:
        r = results[f"{n}/{f}"]
        k = r["kinematic"]
        lines.append(
            f"| {n}, {f} | {_e(r['open']['attitude_drift_max_rad'])} "
            f"| {_e(k['attitude_drift_max_rad'])} "
            f"| {_e(k.get('verify_drift_rad', float('nan')))} "
            f"| {r['open'].get('occluded_samples', 'n/a')} |"
        )
    lines.append("\n## 0.5 px measurement noise, open and closed loop\n")
    lines.append(
        "| row | loop | drift max [rad] | drift final [rad] | final error [px] "
        "| noise-free [px] | peak torque / limit | status |"
    )
    lines.append("|---|---|---:|---:|---:|---:|---:|---|")
    for n, f in ROWS:
        r = results[f"{n}/{f}"]
        for loop, key in (("open", "open_noise"), ("closed", "closed_noise")):
            a = r.get(key)
            if a is None:
                lines.append(f"| {n}, {f} | {loop} | not flown yet | | | | | |")
                continue
            clean = a.get("final_error_noise_free_px")
            if clean is None and loop == "open":  # open loop, noise leaves the motion alone
                clean = r["open"]["final_error_px"]
            lines.append(
                f"| {n}, {f} | {loop} | {_e(a['attitude_drift_max_rad'])} "
                f"| {_e(a['attitude_drift_final_rad'])} | {_px(a['final_error_px'])} "
                f"| {_px(clean) if clean else 'n/a'} | {a['peak_torque_ratio']:.3f} "
                f"| {a['status']} |"
            )
    lines.append(FOOTER)
    dr = results.get("executed_drift")
    if dr:
        lines += drift_lines(dr)
    mc = results.get("monte_carlo")
    if mc:
        lines += monte_carlo_lines(mc)
    return "\n".join(lines) + "\n"


MC_FIGURES = (
    ("flight_drift_max_rad", "attitude drift max [rad]", "e"),
    ("flight_final_error_px", "final error, worst camera [px]", "f"),
    ("flight_peak_torque_ratio", "peak torque / limit", "f"),
    ("flight_tracking_error_rad", "tracking max [rad]", "e"),
)


def monte_carlo_summary(csv_path: Path) -> dict:
    """Distributions (median, 95th percentile, max) per experiment of a montecarlo campaign's
    results file (``reactionless campaign src/reactionless/campaigns/montecarlo.toml``)."""
    import numpy as np

    from reactionless.campaign.store import read_rows

    rows = read_rows(csv_path)
    out: dict = {"source": csv_path.name, "experiments": []}
    for exp in sorted({r.experiment for r in rows}, key=lambda e: (e != "open", e)):
        mine = [r for r in rows if r.experiment == exp and r.kind == "execute"]
        flown = [r for r in mine if r.flight_drift_max_rad is not None]
        d: dict = {"name": exp, "runs": len(mine), "flown": len(flown)}
        d["succeeded"] = sum(r.status == "success" for r in flown)
        d["occluded_runs"] = sum(bool(r.flight_occluded_samples) for r in flown)
        for key, _, _ in MC_FIGURES:
            if key == "flight_final_error_px":
                vals = [max(c.flight_final_error_px for c in r.cameras) for r in flown]
            else:
                vals = [getattr(r, key) for r in flown]
            if vals:
                v = np.asarray(vals, dtype=float)
                d[key] = {
                    "median": float(np.median(v)),
                    "p95": float(np.percentile(v, 95)),
                    "max": float(v.max()),
                }
        out["experiments"].append(d)
    return out


def monte_carlo_lines(mc: dict) -> list[str]:
    lines = [MC_TEXT]
    lines.append(
        "| loop | flights | "
        + " | ".join(f"{label}: median / p95 / max" for _, label, _ in MC_FIGURES)
        + " | images with a hidden corner | targets met |"
    )
    lines.append("|---|---:|" + "---:|" * len(MC_FIGURES) + "---:|---:|")
    for d in mc["experiments"]:
        exp = d["name"]
        cells = []
        for key, _, fmt in MC_FIGURES:
            st = d.get(key)
            if st is None:
                cells.append("n/a")
                continue
            f = _e if fmt == "e" else (lambda x: f"{x:.2f}")
            cells.append(" / ".join(f(st[k]) for k in ("median", "p95", "max")))
        lines.append(
            f"| {exp} | {d['flown']} of {d['runs']} | "
            + " | ".join(cells)
            + f" | {d['occluded_runs']} runs | {d['succeeded']} of {d['flown']} |"
        )
    n = max(d["runs"] for d in mc["experiments"])
    lines.append(f"\nFrom `{mc['source']}` ({n} seeds per loop).\n")
    return lines


def drift_summary(csv_paths: list[Path]) -> dict:
    """Per scenario row of executed_drift campaign results files: runs, verified, verify's
    executed drift [rad] (median, max) and the executed final error [px] (max over runs of the
    worse camera). Several files (parts of the spec run separately) are read in order; a
    scenario, feature count and seed met twice keeps its last row (a later file re-ran it)."""
    import numpy as np

    from reactionless.campaign.store import read_rows

    by_key: dict = {}
    for path in csv_paths:
        for r in read_rows(path):
            if r.kind == "rrt":
                by_key[(r.scenario, r.features, r.seed)] = r
    rows: dict = {}
    for r in by_key.values():
        rows.setdefault((r.scenario, r.features), []).append(r)
    out: dict = {"sources": [p.name for p in csv_paths], "rows": []}
    for (name, nf), mine in sorted(rows.items()):
        drift = np.array(
            [
                r.executed_attitude_drift_rad
                for r in mine
                if r.executed_attitude_drift_rad is not None
            ]
        )
        err = [
            max(e)
            for r in mine
            if (
                e := [
                    c.executed_final_feature_error_px
                    for c in r.cameras
                    if c.executed_final_feature_error_px is not None
                ]
            )
        ]
        out["rows"].append(
            {
                "scenario": name,
                "features": int(nf),
                "runs": len(mine),
                "verified": sum(bool(r.verified) for r in mine),
                "failures": sorted(
                    {f for r in mine for f in (r.verify_failures or "").split(";") if f}
                ),
                "drift_median": float(np.median(drift)) if drift.size else None,
                "drift_max": float(drift.max()) if drift.size else None,
                "final_error_max": max(err) if err else None,
            }
        )
    return out


def drift_lines(dr: dict) -> list[str]:
    lines = [DRIFT_CAMPAIGN_TEXT]
    lines.append(
        "| scenario | features | runs | verified | executed drift [rad]: median / max "
        "| executed final error, worse camera [px]: max | verify failures |"
    )
    lines.append("|---|---:|---:|---:|---:|---:|---|")
    for d in dr["rows"]:
        dm = (
            f"{_e(d['drift_median'])} / {_e(d['drift_max'])}"
            if d["drift_median"] is not None
            else "n/a"
        )
        fe = f"{d['final_error_max']:.3g}" if d["final_error_max"] is not None else "n/a"
        lines.append(
            f"| {d['scenario']} | {d['features']} | {d['runs']} | {d['verified']} | {dm} "
            f"| {fe} | {', '.join(d['failures']) or 'none'} |"
        )
    src = ", ".join(f"`{s}`" for s in dr["sources"])
    lines.append(f"\nFrom {src} (in docs/drift/).\n")
    return lines


DRIFT_CAMPAIGN_TEXT = """
## Executed drift of the shipped scenarios over seeds

`reactionless campaign src/reactionless/campaigns/executed_drift.toml --out drift.csv` plans
every shipped scenario row over seeds 0-19 with its file's own options (no wall-clock budget)
and verifies each plan as its file would be: the drift column is `verify`'s re-simulation of the
file's motion (version 2: the cubic Hermite, the base from momentum conservation; limit
**1e-9 rad**), the final error `verify`'s executed final feature error (target 0.5 px). Then
`python tools/make_execution_doc.py --from-results --drift drift.csv` writes this table (several
CSV files, parts of the spec run separately, may be given). A Table II row missing below is in
docs/results.md (`reactionless reproduce`, 20 seeds, verified with the same limit). The `hard`
suite's rows are in docs/hard.md.
"""


MC_TEXT = """
## Robustness of the flight: Monte Carlo over model errors

`reactionless campaign src/reactionless/campaigns/montecarlo.toml` (the one campaign harness,
`kind = "execute"`: docs/campaigns.md) flies one plan of `symmetric-physical` (6 features,
planner seed 0) once per seed in MuJoCo, each seed drawing a true world that the planner did not
model: every body's mass, rotational inertia and centre of mass within +-10 %, each camera's
`fx`, `fy`, `cx`, `cy` within +-2 %, an initial base rate of 1e-6 rad/s in a random direction
(a small non-zero momentum), and 0.5 px measurement noise. The plan, the feed-forward and the
closed-loop law keep the nominal model. Then
`python tools/make_execution_doc.py --monte-carlo montecarlo.csv --from-results` writes this
table (distributions over the flights; final error: the worse camera, measured with the noise).

What it shows: the plan is reactionless for the nominal inertias only. With +-10 % errors the
true coupling inertia differs and the base turns (the drift column: about four orders of
magnitude above the nominal flight's 1.2e-8 rad); the initial base rate adds `1e-6 rad/s x` the
flight's duration (about 1.8e-5 rad). Open loop, the intrinsics errors move the image (a 2 %
error of `cx` is 6 px): the cameras end where the plan says, which is not where the true
cameras see the goal image. Closed loop, the law drives the measured image to the planned one,
so the worse camera's final error falls from ~6 px to ~1-2 px (the 0.5 px noise, low-passed,
and the model errors of the law itself), at the price of more base drift (the corrections are
reactionless for the nominal model only).
"""


HEADER = (ROOT / "tools" / "execution_doc.md.in").read_text()
DRIFT_TEXT = """\
The columns fly the same plan three ways: MuJoCo under joint torques; the plan's own joint
motion (version 2: the cubic Hermite with the law's rates at both ends of each interval)
tracked perfectly at 1 kHz (`--engine kinematic`); and `verify`'s re-simulation of the file
(the same Hermite, 8 Magnus substeps per interval). The two kinematic columns agree: the flown
reference is the file's motion. The torque-controlled flight adds the PD's tracking error
(the rate steps at the samples, where the next extension holds another feature rate): a few
1e-4 rad of joint error and the drift of the last column but one. Hidden corners: camera
images in which a link of the robot lies on a line of sight from the camera to a corner of its
target (`occluded_samples` of `execute --json`: the URDF's link geometry against each line of
sight, at every image).
"""
FOOTER = """
With noise, `final error` is what the noisy measurement reports at the last image (the noise is
0.5 px per feature, about 0.87 px per camera for three features); `noise-free` is the same last
image measured without the noise (open loop the noise does not change the motion, so it is the
noise-free flight's). Closed loop, the drift target of 1e-6 rad is the open loop's; what the
closed loop adds is the PD's tracking of a reference that the images move.
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--from-results", action="store_true", help="only rewrite the doc")
    ap.add_argument(
        "--flights",
        nargs="+",
        choices=list(FLIGHTS),
        default=list(FLIGHTS),
        help="fly only these (the others are kept from the results file)",
    )
    ap.add_argument("--results", type=Path, default=RESULTS, help="results JSON to update")
    ap.add_argument(
        "--monte-carlo",
        type=Path,
        metavar="CSV",
        help="results of the montecarlo campaign: summarise them into the results and the doc",
    )
    ap.add_argument(
        "--drift",
        type=Path,
        nargs="+",
        metavar="CSV",
        help="results of the executed_drift campaign (or its parts): tabulate them",
    )
    args = ap.parse_args()
    results_path = args.results
    old = json.loads(results_path.read_text()) if results_path.exists() else {}
    if args.from_results:
        results = old
    else:
        kept = (
            old
            if args.flights != list(FLIGHTS)
            else {k: old.get(k) for k in ("monte_carlo", "executed_drift")}
        )
        results = run(args.workers, args.flights, {k: v for k, v in kept.items() if v})
    if args.monte_carlo:
        results["monte_carlo"] = monte_carlo_summary(args.monte_carlo)
    if args.drift:
        results["executed_drift"] = drift_summary(args.drift)
    changed = bool(args.monte_carlo or args.drift)
    if not args.from_results or changed:
        results_path.write_text(json.dumps(results, indent=1, sort_keys=True) + "\n")
    needed = ("kinematic", "open")
    if all(all(k in results.get(f"{n}/{f}", {}) for k in needed) for n, f in ROWS):
        DOC.write_text(render(results))
        print(f"wrote {DOC}")
    if not args.from_results or changed:
        print(f"wrote {results_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
