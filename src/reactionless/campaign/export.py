"""Other formats of a results file, written from its typed rows: Parquet (the ``[parquet]``
extra, pyarrow) and OMPL's benchmark log (plain text, no dependency). The CSV stays the file a
campaign appends to and resumes from; an export is a snapshot of it."""

from __future__ import annotations

import math
import re
import socket
import time
from collections.abc import Mapping, Sequence
from dataclasses import fields
from pathlib import Path
from typing import Any

from reactionless.campaign.row import CAMERA_COLUMNS, RunRow, columns
from reactionless.campaign.store import read_rows
from reactionless.errors import CampaignError

__all__ = ["to_parquet", "to_ompl_logs", "ompl_logs_dir", "run_settings", "OMPL_STATUS"]

#: the ``status`` enum of the OMPL benchmark log (value = index)
OMPL_STATUS = ("success", "unsettled", "failure", "interrupted", "error")


def to_parquet(results: str | Path, out: str | Path, keys: Sequence[str] | None = None) -> Path:
    """Write the rows of the CSV ``results`` (only ``keys``, when given) to the Parquet file
    ``out``, one column per results column, typed (empty cells are nulls)."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as exc:
        raise CampaignError("Parquet needs pyarrow: pip install 'reactionless[parquet]'") from exc
    out = Path(out)
    if not out.parent.is_dir():
        raise CampaignError(f"--parquet {str(out)!r}: folder {str(out.parent)!r} does not exist")
    rows = read_rows(results, keys)
    cameras: list[str] = []
    for r in rows:
        cameras += [c.name for c in r.cameras if c.name not in cameras]
    cols = columns(cameras)
    records = [r.to_record(cameras) for r in rows]
    table = pa.Table.from_pylist(records, schema=None) if records else pa.table({})
    if records:
        table = table.select([c for c in cols if c in table.column_names])
    tmp = out.with_name(f".{out.name}.tmp")
    try:
        pq.write_table(table, tmp)
        tmp.replace(out)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise CampaignError(f"--parquet {str(out)!r}: cannot write: {exc.strerror or exc}") from exc
    return out


# -- OMPL's benchmark log ---------------------------------------------------------------------
def ompl_logs_dir(results: str | Path) -> Path:
    """The folder of the OMPL benchmark logs of the results file ``results``."""
    p = Path(results)
    return p.with_name(p.stem + ".ompl")


#: run properties of the log: (property name as OMPL writes it, SQL type, value of a row)
def _properties(cameras: Sequence[str]) -> list[tuple[str, str, Any]]:
    types = {"int": "INTEGER", "float": "REAL", "bool": "BOOLEAN"}
    props: list[tuple[str, str, Any]] = [
        ("status", "ENUM", lambda r: OMPL_STATUS.index(r.status) if r.status in OMPL_STATUS else "")
    ]
    for f in fields(RunRow):
        t = str(f.type).split(" ")[0].split("|")[0].strip()
        if t in types:
            props.append((f.name.replace("_", " "), types[t], _getter(f.name)))
    for fig in CAMERA_COLUMNS:
        for cam in cameras:
            props.append((f"{fig}_{cam}".replace("_", " "), "REAL", _camera_getter(fig, cam)))
    return props


def _getter(name: str):
    return lambda r: getattr(r, name)


def _camera_getter(fig: str, cam: str):
    return lambda r: getattr(r.camera(cam), fig)


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("nan" if math.isnan(v) else "inf")
    return str(v)


def _planner_name(r: RunRow, spec_options: Sequence[str]) -> str:
    """One planner of the log per experiment (or kind) and its grid values."""
    name = r.experiment or r.kind
    opts = dict(r.options)
    grid = " ".join(f"{k}={opts[k]}" for k in spec_options if k in opts)
    return f"{name} {grid}".strip()


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "experiment"


def to_ompl_logs(
    results: str | Path,
    out_dir: str | Path | None = None,
    keys: Sequence[str] | None = None,
    name: str = "campaign",
    grid_keys: Sequence[str] | None = None,
    settings: Mapping[str, Mapping[str, Any]] | None = None,
) -> list[Path]:
    """Write the rows of ``results`` (only ``keys``, when given) as OMPL benchmark logs, the
    text format ``ompl::tools::Benchmark`` writes and ``ompl_benchmark_statistics.py`` reads
    (Planner Arena): one log per scenario and feature count (OMPL's *experiment*: one
    problem), in ``out_dir`` (default :func:`ompl_logs_dir`). Each campaign experiment and
    grid combination is a planner (``grid_keys``, default: the options that differ between
    runs of one experiment); its common properties are the planner options shared by all
    its runs; every numeric or boolean column is a run property (``graph states``, ``time``,
    ``solved``, ...; the SQL columns are the CSV's names). ``settings``: more common
    properties per run key (the OMPL settings of ``kind = "ompl"`` runs, which are no CSV
    column: :func:`run_settings`). Returns the files written."""
    rows = read_rows(results, keys)
    if grid_keys is None:  # the options that differ between runs of one experiment
        first: dict[tuple[str, str], dict[str, Any]] = {}
        varied: list[str] = []
        for r in rows:
            o = dict(r.options)
            f = first.setdefault((r.experiment, r.kind), o)
            varied += [k for k in o if o[k] != f.get(k) and k not in varied]
        grid_keys = varied
    out = Path(out_dir) if out_dir is not None else ompl_logs_dir(results)
    out.mkdir(parents=True, exist_ok=True)
    problems: dict[tuple[str, int], list[RunRow]] = {}
    for r in rows:
        problems.setdefault((r.scenario, r.features), []).append(r)
    written = []
    for (scenario, features), runs in problems.items():
        path = out / f"{_slug(scenario)}-{features}.log"
        text = _log(f"{name}:{_slug(scenario)}-{features}", runs, grid_keys, settings or {})
        path.write_text(text, encoding="utf-8")
        written.append(path)
    return written


def run_settings(spec) -> dict[str, dict[str, Any]]:
    """``{run key: {"ompl.<name>": value}}`` of a spec's ``kind = "ompl"`` runs."""
    return {r.key: {f"ompl.{k}": v for k, v in r.ompl} for r in spec.runs if r.ompl}


def _log(
    experiment: str,
    runs: list[RunRow],
    grid_keys: Sequence[str],
    settings: Mapping[str, Mapping[str, Any]],
) -> str:
    from reactionless import __version__

    cameras: list[str] = []
    for r in runs:
        cameras += [c.name for c in r.cameras if c.name not in cameras]
    planners: dict[str, list[RunRow]] = {}
    for r in runs:
        planners.setdefault(_planner_name(r, grid_keys), []).append(r)
    limits = [dict(r.options).get("time_limit") for r in runs]
    limit = max((v for v in limits if isinstance(v, (int, float))), default=math.inf)
    counts = {len(v) for v in planners.values()}
    host = next((r.worker.split(":")[0] for r in runs if r.worker), socket.gethostname())
    props = _properties(cameras)
    L = [
        f"reactionless version {__version__}",
        f"Experiment {_slug(experiment)}",
        f"Running on {host}",
        f"Starting at {time.strftime('%Y-%m-%d %H:%M:%S', time.gmtime())}",
        "<<<|",
        f"campaign {experiment}: {len(runs)} runs of {len(planners)} planners",
        "|>>>",
        "0 is the random seed",
        f"{_cell(float(limit))} seconds per run",
        "0 MB per run",
        *([f"{counts.pop()} runs per planner"] if len(counts) == 1 else []),
        f"{_cell(sum(r.run_time_s or 0.0 for r in runs))} seconds spent to collect the data",
        "1 enum types",
        "status|" + "|".join(OMPL_STATUS),
        f"{len(planners)} planners",
    ]
    for pname, prs in planners.items():
        common = dict(settings.get(prs[0].run_key, {})) | dict(prs[0].options)
        for r in prs[1:]:
            o = dict(settings.get(r.run_key, {})) | dict(r.options)
            common = {k: v for k, v in common.items() if k in o and o[k] == v}
        L.append(pname)
        L.append(f"{len(common)} common properties")
        L += [f"{k} = {v}" for k, v in common.items()]
        L.append(f"{len(props)} properties for each run")
        L += [f"{p} {t}" for p, t, _ in props]
        L.append(f"{len(prs)} runs")
        L += ["".join(f"{_cell(get(r))}; " for _, _, get in props) for r in prs]
        L.append(".")
    return "\n".join(L) + "\n"
