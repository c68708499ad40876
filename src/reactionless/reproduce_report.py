"""Reports of ``reactionless reproduce``, built from the campaign's rows (see
:mod:`reactionless.reproduce`).

A suite's report is a list of :class:`Section`: each turns the rows (:class:`Rows`) into a
summary (plain data: its entry in ``results.json`` and ``--json``), Markdown lines and figures.
Statistics are medians and ranges over the runs of a group (:func:`stats`).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from reactionless.campaign import CAMERA_COLUMNS, RunRow
from reactionless.planfile import atomic_write_bytes

__all__ = [
    "BEGIN",
    "END",
    "Rows",
    "Section",
    "ReportContext",
    "stats",
    "summarize",
    "markdown",
    "splice",
    "write_outputs",
]


class Rows:
    """The rows of a reproduction, by experiment; ``profile(run_key)`` reads a stored profile."""

    def __init__(self, rows: Sequence[RunRow], profile: Callable[[str], dict | None]):
        self.rows = list(rows)
        self._profile = profile

    def of(self, experiment: str, scenario: str | None = None, features: int | None = None):
        return [
            r
            for r in self.rows
            if r.experiment == experiment
            and (scenario is None or r.scenario == scenario)
            and (features is None or r.features == features)
        ]

    def same_seeds(self, experiment: str, like: Sequence[RunRow]) -> list[RunRow]:
        """``experiment``'s rows of the scenarios, feature counts and seeds of ``like``: a
        comparison over the seeds both ran (an ablation may have fewer, ``max_seeds``)."""
        want = {(r.scenario, r.features, r.seed) for r in like}
        return [r for r in self.of(experiment) if (r.scenario, r.features, r.seed) in want]

    def pairs(self, experiment: str) -> list[tuple[str, int]]:
        """The (scenario, features) of an experiment's rows, in order."""
        out: list[tuple[str, int]] = []
        for r in self.of(experiment):
            if (r.scenario, r.features) not in out:
                out.append((r.scenario, r.features))
        return out

    def profile_of(self, row: RunRow) -> dict[str, Any] | None:
        """The stored profile of one run, or None."""
        return self._profile(row.run_key)

    def profile(self, experiment: str, scenario: str | None = None) -> dict[str, Any] | None:
        """The stored profile of the experiment's first run (of ``scenario``) that has one."""
        for r in self.of(experiment, scenario):
            p = self._profile(r.run_key)
            if p is not None:
                return p
        return None


@dataclass(frozen=True)
class ReportContext:
    """What a section's Markdown may need besides its summary: the seeds per row, the wall
    time of this invocation, the summed worker time of the runs (earlier invocations' included
    when resumed), the command that regenerates the report, and the figure folder (relative
    link)."""

    seeds: int
    wall_s: float
    command: str
    img: str = ""
    worker_s: float = 0.0


@dataclass(frozen=True)
class Section:
    """One part of a suite's report.

    Attributes:
        key: its entry in the summary (``results.json``, ``--json``).
        summary: rows -> plain data (None or empty: the section is left out).
        markdown: (summary, context) -> Markdown lines.
        figures: (rows, folder) -> the PNG files written (optional).
    """

    key: str
    summary: Callable[[Rows], Any]
    markdown: Callable[[Any, ReportContext], list[str]]
    figures: Callable[[Rows, Path], list[Path]] | None = None


# -- statistics ---------------------------------------------------------------------------------
def _finite(xs) -> list[float]:
    return [float(x) for x in xs if x is not None and math.isfinite(float(x))]


def _med(xs) -> float:
    v = sorted(_finite(xs))
    if not v:
        return math.nan
    n = len(v)
    return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])


def _rng(xs) -> list[float]:
    v = _finite(xs)
    return [min(v), max(v)] if v else [math.nan, math.nan]


def _max(xs) -> float:
    v = _finite(xs)
    return max(v) if v else math.nan


def _min(xs) -> float:
    v = _finite(xs)
    return min(v) if v else math.nan


SCALAR_STATS = (
    "law_evaluations",
    "nodes",
    "nodes_before_settling",
    "settle_steps",
    "iterations",
    "wall_time_s",
    "total_base_reaction_rad",
    "executed_attitude_drift_rad",
    "min_mu",
    "peak_joint_velocity_norm",
    "max_feature_drift_px",
    "joint_rms_acceleration",
    "joint_reversals",
    "feature_rms_acceleration",
    "feature_reversals",
)


def stats(group: Sequence[RunRow]) -> dict[str, Any]:
    """Medians, ranges and extremes of a group of runs: over its solved runs, or over all of
    them when none is solved. Per-camera figures are ``{camera name: value}``."""
    ok = [r for r in group if r.solved]
    g = ok or list(group)
    out: dict[str, Any] = {
        "runs": len(group),
        "solved": len(ok),
        "success_rate": len(ok) / len(group) if group else math.nan,
        "reached_goal_rate": (
            sum(r.status == "success" for r in group) / len(group) if group else math.nan
        ),
        "reasons": sorted({r.reason for r in group if not r.solved}),
        "failed_checks": sorted(
            {c for r in group if not r.solved for c in r.verify_failures.split(";") if c}
        ),
    }
    for name in SCALAR_STATS:
        xs = [getattr(r, name) for r in g]
        out[f"{name}_median"] = _med(xs)
        out[f"{name}_range"] = _rng(xs)
        out[f"{name}_max"] = _max(xs)
        out[f"{name}_min"] = _min(xs)
    out["executed_attitude_drift_rad_range_all"] = _rng(
        [r.executed_attitude_drift_rad for r in group]
    )
    cams: list[str] = []
    for r in g:
        cams += [c.name for c in r.cameras if c.name not in cams]
    for fig in CAMERA_COLUMNS:
        out[f"{fig}_median"] = {c: _med([getattr(r.camera(c), fig) for r in g]) for c in cams}
        out[f"{fig}_range"] = {c: _rng([getattr(r.camera(c), fig) for r in g]) for c in cams}
    return out


# -- assembling ---------------------------------------------------------------------------------
def summarize(sections: Sequence[Section], rows: Rows) -> dict[str, Any]:
    """Every section's summary, by key (sections without rows are left out)."""
    out: dict[str, Any] = {}
    for s in sections:
        v = s.summary(rows)
        if v:
            out[s.key] = v
    return out


def markdown(
    title: str, intro: Sequence[str], sections: Sequence[Section], summary: dict, ctx: ReportContext
) -> str:
    lines = [f"# {title}", "", *intro, ""]
    for s in sections:
        if s.key in summary:
            lines += s.markdown(summary[s.key], ctx)
    lines.append("")
    return "\n".join(lines)


def write_outputs(
    title: str,
    intro: Sequence[str],
    sections: Sequence[Section],
    rows: Rows,
    summary: dict[str, Any],
    out_dir: str | Path,
    ctx: ReportContext,
    report: str | Path | None = None,
    draw: bool = True,
) -> list[Path]:
    """Write results.json, table.md, results.md and (with ``draw``) the figures into
    ``out_dir``; also the Markdown to ``report`` (figure links relative to it) when given: the
    whole file, or, when it already holds the :data:`BEGIN` and :data:`END` markers, only what
    is between them (:func:`splice`: the hand-written rest is kept)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    text = json.dumps(_jsonable(summary), indent=1, default=str)
    atomic_write_bytes(out / "results.json", lambda f: f.write(text.encode()))
    md = markdown(title, intro, sections, summary, ctx)
    for name in ("table.md", "results.md"):
        atomic_write_bytes(out / name, lambda f: f.write(md.encode()))
    written = [out / "results.json", out / "table.md", out / "results.md"]
    if draw:
        for s in sections:
            if s.figures is not None and s.key in summary:
                written += s.figures(rows, out)
    if report:
        rp = Path(report)
        rel = os.path.relpath(out, rp.parent)
        ctx2 = replace(ctx, img=f"{rel}/")
        md2 = markdown(title, intro, sections, summary, ctx2)
        old = rp.read_text() if rp.exists() else ""
        if BEGIN in old and END in old:
            md2 = splice(old, md2)
        atomic_write_bytes(rp, lambda f: f.write(md2.encode()))
        written.append(rp)
    return written


#: the markers of a report's generated part (:func:`write_outputs`)
BEGIN = "<!-- reactionless reproduce: generated from here -->"
END = "<!-- reactionless reproduce: generated up to here -->"


def splice(page: str, generated: str) -> str:
    """``page`` with what lies between its :data:`BEGIN` and :data:`END` markers replaced by
    ``generated`` without its first line (the title: the page has its own)."""
    head, _, rest = page.partition(BEGIN)
    _, _, tail = rest.partition(END)
    body = generated.split("\n", 1)[1].strip("\n")
    return f"{head}{BEGIN}\n{body}\n{END}{tail}"


def _jsonable(d: Any) -> Any:
    """``d`` with non-finite floats as strings (strict JSON has no inf or nan)."""
    if isinstance(d, dict):
        return {k: _jsonable(v) for k, v in d.items()}
    if isinstance(d, list | tuple):
        return [_jsonable(v) for v in d]
    if isinstance(d, float) and not math.isfinite(d):
        return str(d)
    return d


# -- number formatting (shared by the sections) ---------------------------------------------------
def fmt(x: Any) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    x = float(x)
    return f"{x:.2e}" if (x != 0 and (abs(x) < 1e-2 or abs(x) >= 1e4)) else f"{x:.3g}"


def fmt_count(x: Any) -> str:
    """A count (nodes, iterations), rounded to an integer."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return f"{float(x):.0f}"


def fmt_count_range(r: Sequence[float]) -> str:
    return f"[{fmt_count(r[0])}, {fmt_count(r[1])}]"


def fmt_cams(v: Any) -> str:
    """Per-camera values (a {camera: value} dict or a sequence), comma-separated."""
    vals = list(v.values()) if isinstance(v, dict) else list(v)
    return ", ".join(fmt(x) for x in vals)


def fmt_range(r: Sequence[float]) -> str:
    return f"[{fmt(r[0])}, {fmt(r[1])}]"


def pct(x: float) -> str:
    return "-" if x is None or math.isnan(x) else f"{x * 100:.0f} %"
