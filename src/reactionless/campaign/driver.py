"""The driver: submit the runs of a spec not yet in the results file, write each row as it
finishes, retry runs whose worker died, stop at once when asked.

Only the driver writes the results file, so that a campaign stopped at any point resumes where
it stopped. A run whose worker dies is retried (``retries`` times, alone on the pool when local,
so that one crashing run does not use up the retries of its neighbours).
"""

from __future__ import annotations

import math
import statistics
from collections import Counter, deque
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from reactionless.campaign.backends import make_backend, single_thread_env
from reactionless.campaign.row import RunRow, columns
from reactionless.campaign.spec import CampaignSpec, Run
from reactionless.campaign.store import ResultsFile
from reactionless.campaign.worker import run_one
from reactionless.errors import CampaignError

__all__ = ["CampaignReport", "Progress", "run_campaign", "summary_table"]

#: ``progress(done, total, solved, lost)``: called after every row
Progress = Callable[[int, int, int, int], None]


@dataclass
class CampaignReport:
    """What a campaign did: counts, lost runs, and the per-group summary. ``keys`` are the run
    keys of the spec that have a row in ``out`` (to read them back: :func:`read_rows`)."""

    name: str
    out: str
    backend: str
    total: int
    done_before: int
    completed: int
    lost: list[dict[str, Any]] = field(default_factory=list)
    interrupted: bool = False
    dropped_partial_row: bool = False
    groups: list[dict[str, Any]] = field(default_factory=list)
    grid_keys: tuple[str, ...] = ()
    keys: tuple[str, ...] = ()

    @property
    def remaining(self) -> int:
        return self.total - self.done_before - self.completed

    @property
    def exit_code(self) -> int:
        if self.interrupted:
            return 130
        return 1 if self.lost else 0

    def to_dict(self) -> dict[str, Any]:
        solved = sum(g["solved"] for g in self.groups)
        runs = sum(g["runs"] for g in self.groups)
        return {
            "campaign": self.name,
            "out": self.out,
            "backend": self.backend,
            "runs_total": self.total,
            "runs_done_before": self.done_before,
            "runs_completed": self.completed,
            "runs_remaining": self.remaining,
            "runs_lost": len(self.lost),
            "lost": self.lost,
            "interrupted": self.interrupted,
            "dropped_partial_row": self.dropped_partial_row,
            "solved": solved,
            "success_rate": solved / runs if runs else None,
            "groups": self.groups,
        }


def run_campaign(
    spec: CampaignSpec,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    backend: str = "processes",
    should_stop: Callable[[], bool] | None = None,
    max_runs: int | None = None,
    progress: Progress | None = None,
    worker: Callable[..., RunRow] = run_one,
    poll_s: float = 0.1,
    fresh: bool = False,
) -> CampaignReport:
    """Run every run of ``spec`` not yet in ``out`` and append its row there.

    ``backend``: ``"processes"`` (local processes, default) or ``"dask"`` (a LocalCluster on
    127.0.0.1 with ``workers`` single-threaded workers); ``scheduler`` (``tcp://host:port``)
    uses an existing Dask cluster instead. ``max_runs`` stops after that many new rows;
    ``should_stop`` is polled every ``poll_s``: when it turns true nothing more is submitted,
    rows finished meanwhile are kept and the local workers are terminated at once (runs in
    progress are dropped; running again resumes). ``worker`` is the run function (a top-level
    picklable function with :func:`run_one`'s signature). ``fresh`` empties ``out`` first.
    """
    if workers is not None and (not _is_int(workers) or workers < 1):
        raise CampaignError(f"--workers {workers!r}: expected an integer >= 1")
    if max_runs is not None and (not _is_int(max_runs) or max_runs < 0):
        raise CampaignError(f"--max-runs {max_runs!r}: expected an integer >= 0")
    stop = should_stop or (lambda: False)
    peers = any(r.kind == "ompl" for r in spec.runs)
    if peers:  # one line naming the extra before anything runs; a fresh process per run
        from reactionless.campaign.ompl_peer import need_ompl

        need_ompl()
    preload = ("ompl.control", "reactionless.campaign.ompl_peer") if peers else ()
    be = make_backend(backend, workers, scheduler, peers, preload)
    out = Path(out)
    results = ResultsFile(out, columns(spec.cameras), fresh=fresh)
    by_key = {r.key: r for r in spec.runs}
    done: dict[str, tuple[bool, int | None, float | None]] = {}
    for k, r in results.existing.items():
        if k in by_key:
            done[k] = _outcome(r)
    todo = deque(r for r in spec.runs if r.key not in done)
    report = CampaignReport(
        name=spec.name,
        out=str(out),
        backend=be.description,
        total=len(spec.runs),
        done_before=len(done),
        completed=0,
        dropped_partial_row=results.dropped_partial,
        grid_keys=spec.grid_keys,
    )
    try:
        if todo and not (max_runs == 0) and not stop():
            with single_thread_env():
                _drive(
                    spec, be, todo, results, done, report, stop, max_runs, progress, worker, poll_s
                )
    finally:
        results.close()
    report.groups = _groups(spec, done)
    report.keys = tuple(r.key for r in spec.runs if r.key in done)
    return report


def _outcome(row: dict[str, Any] | RunRow) -> tuple[bool, int | None, float | None]:
    """``(solved, nodes, wall_time_s)`` of a row, typed or as read from the CSV."""
    if isinstance(row, RunRow):
        row = {"solved": row.solved, "nodes": row.nodes, "wall_time_s": row.wall_time_s}

    def num(v: Any, kind):
        try:
            x = kind(v)
        except (TypeError, ValueError):
            return None
        return x if isinstance(x, int) or math.isfinite(x) else None

    solved = row.get("solved")
    solved = solved is True or (isinstance(solved, str) and solved.strip().lower() == "true")
    return solved, num(row.get("nodes"), int), num(row.get("wall_time_s"), float)


def _drive(spec, be, todo, results, done, report, stop, max_runs, progress, worker, poll_s):
    attempts: Counter[str] = Counter()
    suspects: set[str] = set()
    inflight: dict[Any, Run] = {}
    written = 0
    killed = False

    def accept(run: Run, row: RunRow) -> None:
        nonlocal written
        if run.key in done:  # never twice
            return
        row = replace(
            row,
            run_key=run.key,
            experiment=run.experiment,
            kind=run.kind,
            scenario=run.scenario,
            features=run.features,
            seed=run.seed,
        )
        results.write(row)
        done[run.key] = _outcome(row)
        written += 1
        report.completed += 1
        if progress is not None:
            solved = sum(d[0] for d in done.values())
            progress(len(done), report.total, solved, len(report.lost))

    def failed(run: Run, exc: BaseException) -> None:
        attempts[run.key] += 1
        if attempts[run.key] > spec.retries:
            suspects.discard(run.key)
            report.lost.append(
                {
                    "run_key": run.key,
                    "experiment": run.experiment,
                    "scenario": run.scenario,
                    "features": run.features,
                    "seed": run.seed,
                    "options": dict(run.group),
                    "attempts": attempts[run.key],
                    "error": _line(f"{type(exc).__name__}: {exc}") or type(exc).__name__,
                }
            )
        else:
            if be.isolate:
                suspects.add(run.key)
            todo.appendleft(run)

    def collect(futs) -> bool:
        broken = False
        for f in futs:
            run = inflight.pop(f)
            try:
                row = f.result()
            except Exception as exc:  # the worker died or could not run the function
                broken = broken or be.broken(exc)
                failed(run, exc)
            else:
                suspects.discard(run.key)
                accept(run, row)
        return broken

    be.start()
    try:
        while todo or inflight:
            if stop():
                report.interrupted = True
                break
            # submit: up to capacity; a suspect of a broken pool runs alone
            broken = False
            while todo:
                if max_runs is not None and written + len(inflight) >= max_runs:
                    break
                if len(inflight) >= be.capacity():
                    break
                if any(r.key in suspects for r in inflight.values()):
                    break
                if todo[0].key in suspects and inflight:
                    break
                run = todo.popleft()
                try:
                    fut = be.submit(
                        worker, run.worker_kwargs(spec.verify), run.key, attempts[run.key]
                    )
                except Exception as exc:  # the pool broke before we saw it: not this run's fault
                    if not be.broken(exc):
                        raise
                    todo.appendleft(run)
                    broken = True
                    break
                inflight[fut] = run
            if not inflight and not broken:
                break  # max_runs reached
            if collect(be.wait(list(inflight), poll_s)) or broken:
                # the pool is broken: every other run in flight fails too; then a fresh pool
                be.wait_all(list(inflight))
                collect(list(inflight))
                if not stop():
                    be.restart()
        if report.interrupted:
            # keep what finished meanwhile, then stop the rest
            collect([f for f in list(inflight) if f.done()])
            killed = True
    finally:
        be.close(kill=killed or bool(inflight))


def _groups(spec: CampaignSpec, done: dict[str, tuple]) -> list[dict[str, Any]]:
    groups: dict[tuple, dict[str, Any]] = {}
    for r in spec.runs:
        gk = (r.experiment, r.scenario, r.features, r.group)
        g = groups.setdefault(
            gk,
            {
                **({"experiment": r.experiment} if r.experiment else {}),
                "scenario": r.scenario,
                "features": r.features,
                "options": dict(r.group),
                "expected": 0,
                "runs": 0,
                "solved": 0,
                "_nodes": [],
                "_wall": [],
            },
        )
        g["expected"] += 1
        if r.key in done:
            solved, nodes, wall = done[r.key]
            g["runs"] += 1
            g["solved"] += int(solved)
            if nodes is not None:
                g["_nodes"].append(nodes)
            if wall is not None:
                g["_wall"].append(wall)
    out = []
    for g in groups.values():
        nodes, wall = g.pop("_nodes"), g.pop("_wall")
        g["success_rate"] = g["solved"] / g["runs"] if g["runs"] else None
        g["median_nodes"] = statistics.median(nodes) if nodes else None
        g["median_wall_time_s"] = statistics.median(wall) if wall else None
        out.append(g)
    return out


def summary_table(report: CampaignReport) -> str:
    """The end-of-campaign table: one line per (experiment) x scenario x features x option
    combination."""
    with_exp = any("experiment" in g for g in report.groups)
    head = [*(["experiment"] if with_exp else []), "scenario", "features", *report.grid_keys]
    head += ["runs", "success", "median nodes", "median wall time [s]"]
    rows = []
    for g in report.groups:
        rate = "-" if g["success_rate"] is None else f"{100 * g['success_rate']:.0f}%"
        mn = "-" if g["median_nodes"] is None else f"{g['median_nodes']:g}"
        mw = "-" if g["median_wall_time_s"] is None else f"{g['median_wall_time_s']:.3g}"
        runs = f"{g['runs']}" if g["runs"] == g["expected"] else f"{g['runs']}/{g['expected']}"
        vals = [
            *([g.get("experiment", "")] if with_exp else []),
            g["scenario"],
            str(g["features"]),
            *(f"{g['options'].get(k, '-')}" for k in report.grid_keys),
        ]
        rows.append([*vals, runs, rate, mn, mw])
    widths = [
        max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(head)
    ]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True)).rstrip()]
    for r in rows:
        lines.append("  ".join(v.ljust(w) for v, w in zip(r, widths, strict=True)).rstrip())
    return "\n".join(lines)


def _is_int(v: object) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _line(text: str) -> str:
    return " ".join(str(text).split())
