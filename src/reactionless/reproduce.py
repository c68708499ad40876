"""``reactionless reproduce``: a shipped campaign suite, run by the campaign harness, and a
report built from the campaign's rows.

A suite (:class:`Suite`) is a campaign spec shipped in ``reactionless/campaigns/<name>.toml``
plus the report sections that turn its rows into tables and figures
(:mod:`reactionless.reproduce_report`). ``table2`` (the default) reproduces Table II over
seeds, the ablations of Section V-B, the direct-servoing baseline, the feature-update
comparison and the executed base reaction (``reproduce_table2``). To add a suite: ship its spec,
write its sections, add one entry to :data:`SUITES`.

Runs go to ``OUT/runs.csv`` (one typed row per run, the campaign's columns; profiles for the
figures in ``OUT/runs.profiles/``), tables to ``table.md`` / ``results.md``, the summary to
``results.json``, figures as PNG.
"""

from __future__ import annotations

import time
import tomllib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from reactionless.campaign import (
    CampaignReport,
    CampaignSpec,
    Progress,
    RunRow,
    parse_spec,
    read_profile,
    read_rows,
    run_campaign,
)
from reactionless.campaign.store import profiles_dir
from reactionless.errors import OptionsError
from reactionless.reproduce_report import ReportContext, Rows, Section, summarize, write_outputs

__all__ = [
    "DEFAULT_SUITE",
    "PAPER",
    "ROWS",
    "SUITES",
    "Reproduction",
    "Suite",
    "load_suite",
    "reproduce",
    "select",
    "suite_rows",
    "write_report",
]

#: Table II of the paper: nodes, total base reaction [rad], final joint velocity per arm
#: [rad/s], final error per camera [px] (cameras and arms in the order cam1, cam2).
PAPER = {
    ("symmetric", 6): (1515, 1.71e-17, (9.96e-06, 1.09e-05), (0.8815, 0.4791)),
    ("symmetric", 10): (1572, 1.21e-13, (1.88e-05, 1.80e-05), (0.8739, 0.4904)),
    ("moderately-unsymmetric", 6): (1549, 5.92e-17, (1.29e-05, 9.41e-06), (0.8473, 0.5391)),
    ("moderately-unsymmetric", 10): (1576, 6.42e-15, (2.05e-05, 1.57e-05), (0.8534, 0.5241)),
    ("extremely-unsymmetric", 6): (1694, 9.48e-17, (9.83e-06, 7.22e-06), (0.9203, 0.3923)),
}
#: the tag of experiments that ``--no-extras`` leaves out
EXTRA = "extra"
RESULTS = "runs.csv"


@dataclass(frozen=True)
class Suite:
    """A reproduction suite: its spec file (in ``reactionless/campaigns``), its report title,
    intro (context -> lines), sections and verdict (summary -> exit 0 or 1)."""

    name: str
    spec: str
    title: str
    intro: Callable[[ReportContext], list[str]]
    sections: tuple[Section, ...]
    passed: Callable[[dict[str, Any]], bool]


def _table2() -> Suite:
    from reactionless import reproduce_table2 as t2

    return Suite("table2", "table2.toml", t2.TITLE, t2.intro, t2.SECTIONS, t2.passed)


def _hard() -> Suite:
    from reactionless import reproduce_hard as h

    return Suite("hard", "hard.toml", h.TITLE, h.intro, h.SECTIONS, h.passed)


#: the suites by name (a factory each: their report modules load on use)
SUITES: dict[str, Callable[[], Suite]] = {"table2": _table2, "hard": _hard}
DEFAULT_SUITE = "table2"


def suite(name: str) -> Suite:
    if name not in SUITES:
        raise OptionsError(f"--suite {name!r}: expected one of {', '.join(SUITES)}")
    return SUITES[name]()


def _spec_text(spec_file: str) -> str:
    return (resources.files("reactionless") / "campaigns" / spec_file).read_text()


def load_suite(name: str = DEFAULT_SUITE, seeds: int | None = None) -> CampaignSpec:
    """The campaign spec of a suite (``seeds``: seeds 0..seeds-1 per row)."""
    s = suite(name)
    data = tomllib.loads(_spec_text(s.spec))
    return parse_spec(data, f"campaigns/{s.spec}", seeds=seeds)


def suite_rows(spec: CampaignSpec) -> list[tuple[str, int]]:
    """The scenario rows of a suite: the (scenario, features) of its untagged experiments."""
    out: list[tuple[str, int]] = []
    for r in spec.runs:
        if EXTRA not in r.tags and (r.scenario, r.features) not in out:
            out.append((r.scenario, r.features))
    return out


def select(
    spec: CampaignSpec, rows: Sequence[tuple[str, int]] | None = None, extras: bool = True
) -> CampaignSpec:
    """Keep only the scenario ``rows`` of the untagged experiments (all when None); without
    ``extras``, leave out the experiments tagged ``extra``."""
    if rows is not None:
        known = suite_rows(spec)
        for r in rows:
            if tuple(r) not in known:
                raise OptionsError(
                    f"--rows {r[0]}:{r[1]}: not a row of this suite; choose from "
                    + ", ".join(f"{n}:{f}" for n, f in known)
                )
    keep = None if rows is None else {tuple(r) for r in rows}

    def wanted(run) -> bool:
        if EXTRA in run.tags:
            return extras
        return keep is None or (run.scenario, run.features) in keep

    return spec.subset(wanted)


def seed_major(spec: CampaignSpec) -> CampaignSpec:
    """The runs ordered by seed (stable): a reproduction stopped early has every experiment
    for the first seeds, and resuming with more seeds only appends."""
    from dataclasses import replace

    return replace(spec, runs=tuple(sorted(spec.runs, key=lambda r: r.seed)))


def _table2_rows() -> tuple[tuple[str, int], ...]:
    """Table II's rows, read from the shipped spec (no scenario is loaded)."""
    data = tomllib.loads(_spec_text("table2.toml"))
    out = []
    for e in data["scenarios"]:
        fs = e["features"] if isinstance(e["features"], list) else [e["features"]]
        out += [(e["name"], f) for f in fs]
    return tuple(out)


#: The five Table II rows: (scenario, features), as the ``table2`` suite runs them.
ROWS = _table2_rows()


@dataclass
class Reproduction:
    """What ``reproduce`` did: the campaign's report, the rows of the spec (read back from the
    results file, earlier ones included when resumed), the summary and the files written."""

    suite: Suite
    spec: CampaignSpec
    campaign: CampaignReport
    rows: list[RunRow]
    summary: dict[str, Any]
    wall_s: float
    written: list[Path] = field(default_factory=list)

    @property
    def interrupted(self) -> bool:
        return self.campaign.interrupted

    @property
    def passed(self) -> bool:
        return self.suite.passed(self.summary)


def reproduce(
    out_dir: str | Path,
    *,
    suite_name: str = DEFAULT_SUITE,
    seeds: int | None = None,
    rows: Sequence[tuple[str, int]] | None = None,
    extras: bool = True,
    workers: int | None = None,
    should_stop: Callable[[], bool] | None = None,
    progress: Progress | None = None,
    resume: bool = False,
    command: str = "",
    report: str | Path | None = None,
    run: bool = True,
) -> Reproduction:
    """Run a suite into ``out_dir`` and write its report.

    The runs are a campaign (:func:`reactionless.campaign.run_campaign`) on ``workers`` local
    processes writing ``out_dir/runs.csv``; without ``resume`` that file is emptied first, with
    it the runs already there are kept. When ``should_stop`` turns true the workers are
    terminated at once, and the tables of the finished runs are written (no figures).
    ``run=False`` runs nothing: the report is built from the rows of the spec already in
    ``out_dir/runs.csv`` (however many seeds they have).
    """
    s = suite(suite_name)
    spec = seed_major(select(load_suite(suite_name, seeds), rows, extras))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    if run:
        campaign = run_campaign(
            spec,
            out / RESULTS,
            workers=workers,
            should_stop=should_stop,
            progress=progress,
            fresh=not resume,
        )
        keys: Sequence[str] = campaign.keys
    else:
        keys = [r.key for r in spec.runs]
    wall = time.perf_counter() - t0
    done = read_rows(out / RESULTS, keys)
    if not run:
        have = {r.run_key for r in done}
        keys = [k for k in keys if k in have]
        campaign = CampaignReport(
            spec.name, str(out / RESULTS), "none", len(spec.runs), len(keys), 0, keys=tuple(keys)
        )
    rep = Reproduction(s, spec, campaign, done, {}, wall)
    n_seeds = _seed_count(done)
    worker_s = sum(r.run_time_s or 0.0 for r in done)
    ctx = ReportContext(n_seeds, wall, command, worker_s=worker_s)
    rep.summary, rep.written = write_report(s, done, out, ctx, report, draw=not rep.interrupted)
    if done:  # OMPL's benchmark logs of the runs (docs/campaigns.md)
        from reactionless.campaign.export import to_ompl_logs

        rep.written += to_ompl_logs(
            out / RESULTS, keys=keys, name=spec.name, grid_keys=spec.grid_keys
        )
    return rep


def write_report(
    s: Suite,
    rows: Sequence[RunRow],
    out_dir: str | Path,
    ctx: ReportContext,
    report: str | Path | None = None,
    draw: bool = True,
) -> tuple[dict[str, Any], list[Path]]:
    """The summary of a suite's rows, and its report files (nothing when there is no row)."""
    out = Path(out_dir)
    rs = Rows(rows, lambda key: read_profile(out / RESULTS, key))
    summary = summarize(s.sections, rs)
    if not rows:
        return summary, []
    written = write_outputs(
        s.title, s.intro(ctx), s.sections, rs, summary, out, ctx, report, draw=draw
    )
    profiles = profiles_dir(out / RESULTS)
    return summary, [out / RESULTS, *([profiles] if profiles.is_dir() else []), *written]


def _seed_count(rows: Sequence[RunRow]) -> int:
    """The most seeds any (experiment, scenario, features) of the rows has."""
    seeds: dict[tuple, set[int]] = {}
    for r in rows:
        seeds.setdefault((r.experiment, r.scenario, r.features), set()).add(r.seed)
    return max((len(v) for v in seeds.values()), default=0)
