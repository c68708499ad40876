"""Campaigns: many planning runs (scenarios x seeds x a grid of planner options), one CSV row each.

``reactionless campaign SPEC.toml`` (``docs/campaigns.md``). The spec is validated up front
(:func:`load_spec`); runs go to local worker processes (``concurrent.futures``, the default), a
Dask ``LocalCluster`` bound to 127.0.0.1, or an existing Dask distributed scheduler. Each run is
:func:`run_one`: a top-level function of plain data that loads the scenario in the worker, plans,
verifies the plan from a temporary plan file and returns a plain dict row.

Only the driver writes the results file: one row per run key, appended and flushed as each run
finishes, so that a campaign stopped at any point resumes where it stopped (rows already in the
file are skipped). A run whose worker dies is retried (``retries`` times, alone on the pool when
local, so that one crashing run does not use up the retries of its neighbours).
"""

from __future__ import annotations

import csv
import difflib
import hashlib
import io
import itertools
import json
import logging
import math
import os
import socket
import statistics
import sys
import threading
import time
import tomllib
from collections import Counter, deque
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from reactionless.errors import CampaignError, ReactionlessError

__all__ = [
    "CampaignSpec",
    "CampaignReport",
    "Run",
    "columns",
    "load_spec",
    "parse_spec",
    "run_campaign",
    "run_key",
    "run_one",
]

SPEC_KEYS: tuple[str, ...] = (
    "name",
    "description",
    "scenarios",
    "features",
    "seeds",
    "options",
    "grid",
    "verify",
    "retries",
)
SCENARIO_KEYS = ("name", "features")
SEED_KEYS = ("start", "count")
REJECTION_CAUSES = ("joint_limit", "singularity", "field_of_view", "numerical", "no_parent")
#: columns that measure time (they differ between otherwise identical runs)
TIMING_COLUMNS = ("time", "wall_time_s", "run_time_s", "worker")
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


# -- the spec -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Run:
    """One run of a campaign: plain data, what :func:`run_one` receives.

    Attributes:
        key: the stable run key (:func:`run_key`).
        scenario: the scenario as the spec names it (the ``scenario`` column).
        source: what the worker loads: a built-in name or an absolute file path.
        features: 6 or 10.
        seed: the planner's seed.
        options: every planner option (``PlannerOptions.to_dict()``).
        group: the grid values of this run (the summary's option columns).
    """

    key: str
    scenario: str
    source: str
    features: int
    seed: int
    options: dict[str, Any]
    group: tuple[tuple[str, Any], ...]


@dataclass(frozen=True)
class CampaignSpec:
    """A validated campaign spec (:func:`load_spec`); ``runs`` in execution order."""

    name: str
    description: str
    source: str
    runs: tuple[Run, ...]
    grid_keys: tuple[str, ...]
    verify: bool
    retries: int
    n_cameras: int
    n_arms: int


def run_key(scenario: str, features: int, seed: int, options: dict[str, Any]) -> str:
    """The stable key of a run: a digest of the scenario name (as the spec writes it), the
    feature count, the seed and every planner option. The same inputs give the same key in every
    process, on every machine."""
    ident = {"scenario": scenario, "features": int(features), "seed": int(seed), "options": options}
    text = json.dumps(ident, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def load_spec(path: str | Path) -> CampaignSpec:
    """Read and validate a campaign spec file. Raises :class:`CampaignError` (one line naming the
    file and the key)."""
    p = Path(path)
    try:
        text = p.read_text()
    except FileNotFoundError as exc:
        raise CampaignError(f"{p}: no such campaign spec") from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise CampaignError(f"{p}: cannot read: {getattr(exc, 'strerror', None) or exc}") from exc
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CampaignError(f"{p}: not valid TOML: {exc}") from exc
    return parse_spec(data, str(p), p.resolve().parent)


def parse_spec(
    data: dict[str, Any], where: str = "spec", folder: Path | None = None
) -> CampaignSpec:
    """Validate a campaign spec given as data (the parsed TOML); scenario paths are relative to
    ``folder`` (default: the current directory)."""
    from reactionless.planner import PlannerOptions
    from reactionless.scenario import builtin_scenarios, load_scenario

    folder = folder or Path.cwd()

    def fail(key: str, msg: str) -> CampaignError:
        return CampaignError(f"{where}: {key}: {msg}")

    if not isinstance(data, dict):
        raise CampaignError(f"{where}: expected a table")
    _known(data, "", SPEC_KEYS, fail)
    name = data.get("name", Path(where).stem)
    if not isinstance(name, str) or not name:
        raise fail("name", f"expected a non-empty string, got {_tname(name)}")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise fail("description", f"expected a string, got {_tname(description)}")
    verify = data.get("verify", True)
    if not isinstance(verify, bool):
        raise fail("verify", f"expected true or false, got {_tname(verify)}")
    retries = data.get("retries", 2)
    if not _is_int(retries) or not 0 <= retries <= 100:
        raise fail("retries", f"expected an integer in 0..100, got {retries!r}")

    # seeds
    if "seeds" not in data:
        raise fail("seeds", "missing key (a list of seeds, or {start = 0, count = N})")
    seeds = _seeds(data["seeds"], fail)

    # fixed options and the grid
    option_names = tuple(f.name for f in fields(PlannerOptions))
    fixed = data.get("options", {})
    if not isinstance(fixed, dict):
        raise fail("options", f"expected a table of planner options, got {_tname(fixed)}")
    _known(fixed, "options", option_names, fail)
    grid = data.get("grid", {})
    if not isinstance(grid, dict):
        raise fail("grid", f"expected a table of planner options to lists, got {_tname(grid)}")
    _known(grid, "grid", option_names, fail)
    for k, values in grid.items():
        if k in fixed:
            raise fail(f"grid.{k}", "also set in [options]; set it in one place")
        if not isinstance(values, list) or not values:
            raise fail(f"grid.{k}", f"expected a non-empty list of values, got {_tname(values)}")

    # validate option values against the defaults, one at a time, naming the key
    def normal(opts: dict[str, Any], key: str) -> dict[str, Any]:
        try:
            return PlannerOptions.from_dict(opts).to_dict()
        except (ReactionlessError, TypeError, ValueError) as exc:
            raise fail(key, _line(str(exc))) from exc

    base = PlannerOptions().to_dict()
    fixed_n = {k: normal(base | {k: v}, f"options.{k}")[k] for k, v in fixed.items()}
    grid_n: dict[str, list[Any]] = {}
    for k, values in grid.items():
        norm = [normal(base | fixed | {k: v}, f"grid.{k}[{i}]")[k] for i, v in enumerate(values)]
        for i, v in enumerate(norm):
            if v in norm[:i]:
                raise fail(f"grid.{k}[{i}]", f"duplicate value {values[i]!r}")
        grid_n[k] = norm

    # scenarios
    default_features = data.get("features")
    if default_features is not None:
        _features(default_features, "features", fail)
    if "scenarios" not in data:
        raise fail("scenarios", "missing key (a list of scenario names, paths or tables)")
    entries = data["scenarios"]
    if not isinstance(entries, list) or not entries:
        raise fail("scenarios", f"expected a non-empty list, got {_tname(entries)}")
    builtins = builtin_scenarios()
    loaded: list[tuple[str, str, int, Any, str]] = []
    seen: dict[tuple[str, int], str] = {}
    for i, entry in enumerate(entries):
        key = f"scenarios[{i}]"
        if isinstance(entry, str):
            entry = {"name": entry}
        if not isinstance(entry, dict):
            raise fail(
                key, f"expected a scenario name or a table {{name = ...}}, got {_tname(entry)}"
            )
        _known(entry, key, SCENARIO_KEYS, fail)
        label = entry.get("name")
        if not isinstance(label, str) or not label:
            raise fail(f"{key}.name", f"expected a scenario name or path, got {_tname(label)}")
        if label in builtins:
            source = label
        else:
            sp = Path(label).expanduser()
            sp = sp if sp.is_absolute() else folder / sp
            if not sp.is_file():
                close = difflib.get_close_matches(label, builtins, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise fail(
                    f"{key}.name",
                    f"no scenario {label!r}: not a built-in ({', '.join(builtins)}) "
                    f"nor a file{hint}",
                )
            source = str(sp.resolve())
        if "features" in entry:
            flist = _features(entry["features"], f"{key}.features", fail)
        elif default_features is not None:
            flist = _features(default_features, "features", fail)
        else:
            flist = [None]  # type: ignore[list-item]  # the scenario's own count
        for nf in flist:
            try:
                sc = load_scenario(source, features=nf)
            except ReactionlessError as exc:
                raise fail(key, str(exc)) from exc
            ident = (label, sc.n_features)
            if ident in seen:
                raise fail(key, f"{label!r} with {sc.n_features} features repeats {seen[ident]}")
            seen[ident] = key
            loaded.append((label, source, sc.n_features, sc, key))

    runs: list[Run] = []
    n_cameras = n_arms = 0
    grid_keys = tuple(grid_n)
    combos = list(itertools.product(*grid_n.values())) if grid_n else [()]
    for label, source, nf, sc, key in loaded:
        n_cameras = max(n_cameras, len(sc.mounts))
        n_arms = max(n_arms, len(sc.robot.arm_joints))
        for combo in combos:
            over = fixed_n | dict(zip(grid_keys, combo, strict=True))
            opts = normal(sc.options.to_dict() | over, key)
            group = tuple(zip(grid_keys, combo, strict=True))
            for seed in seeds:
                k = run_key(label, nf, seed, opts)
                runs.append(Run(k, label, source, nf, seed, opts, group))
    return CampaignSpec(
        name=name,
        description=description,
        source=where,
        runs=tuple(runs),
        grid_keys=grid_keys,
        verify=verify,
        retries=retries,
        n_cameras=n_cameras,
        n_arms=n_arms,
    )


def _known(d: dict, key: str, allowed: tuple[str, ...], fail) -> None:
    for k in d:
        if k not in allowed:
            close = difflib.get_close_matches(k, allowed, n=1)
            hint = (
                f"; did you mean {close[0]!r}?"
                if close
                else f"; expected one of {', '.join(allowed)}"
            )
            raise fail(f"{key}.{k}" if key else k, f"unknown key{hint}")


def _seeds(v: Any, fail) -> list[int]:
    if isinstance(v, dict):
        _known(v, "seeds", SEED_KEYS, fail)
        start, count = v.get("start", 0), v.get("count")
        if not _is_int(start) or start < 0:
            raise fail("seeds.start", f"expected an integer >= 0, got {start!r}")
        if count is None:
            raise fail("seeds.count", "missing key")
        if not _is_int(count) or count < 1:
            raise fail("seeds.count", f"expected an integer >= 1, got {count!r}")
        return list(range(start, start + count))
    if not isinstance(v, list) or not v:
        raise fail(
            "seeds", f"expected a non-empty list of integers or {{start, count}}, got {_tname(v)}"
        )
    for i, s in enumerate(v):
        if not _is_int(s) or s < 0:
            raise fail(f"seeds[{i}]", f"expected an integer >= 0, got {s!r}")
        if s in v[:i]:
            raise fail(f"seeds[{i}]", f"duplicate seed {s}")
    return list(v)


def _features(v: Any, key: str, fail) -> list[int]:
    vals = v if isinstance(v, list) else [v]
    if not vals:
        raise fail(key, "expected 6, 10 or a list of them, got an empty list")
    for i, n in enumerate(vals):
        if not _is_int(n) or n not in (6, 10):
            where = f"{key}[{i}]" if isinstance(v, list) else key
            raise fail(where, f"expected 6 or 10, got {n!r}")
    if len(set(vals)) != len(vals):
        raise fail(key, f"duplicate feature counts in {vals}")
    return vals


def _is_int(v: object) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _tname(v: Any) -> str:
    return {dict: "a table", list: "a list", str: "a string", bool: "a boolean"}.get(
        type(v), type(v).__name__
    )


# -- columns --------------------------------------------------------------------------------------
def columns(n_cameras: int = 2, n_arms: int = 2) -> list[str]:
    """The results file's columns, in order (``docs/campaigns.md`` gives their units)."""
    from reactionless.planner import PlannerOptions

    return [
        "run_key",
        "scenario",
        "features",
        "seed",
        # OMPL benchmark fields
        "time",
        "solved",
        "graph_states",
        # ours
        "status",
        "reason",
        "verified",
        "verify_failures",
        "iterations",
        "nodes",
        "path_nodes",
        "settle_steps",
        *(f"rejections_{c}" for c in REJECTION_CAUSES),
        "total_base_reaction_rad",
        *(f"final_feature_error_px_cam{i + 1}" for i in range(n_cameras)),
        *(f"final_joint_velocity_norm_arm{i + 1}" for i in range(n_arms)),
        "min_mu",
        "best_distance",
        "wall_time_s",
        "run_time_s",
        "worker",
        *(f"opt_{f.name}" for f in fields(PlannerOptions)),
    ]


# -- the worker -----------------------------------------------------------------------------------
_local = threading.local()
_threads_limited = False


def _limit_threads() -> None:
    """One BLAS/OpenMP thread in this process (libraries loaded later read the variables;
    threadpoolctl, when installed, limits those already loaded)."""
    global _threads_limited
    if _threads_limited:
        return
    for var in THREAD_VARS:
        os.environ[var] = "1"
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        pass
    else:
        threadpool_limits(1)
    _threads_limited = True


def _init_local_worker() -> None:
    """Initializer of the local worker processes: the driver alone handles Ctrl-C."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _limit_threads()


def _scenario(source: str, features: int):
    """The loaded scenario, cached per thread (the robot model holds mutable Pinocchio data)."""
    cache = getattr(_local, "scenarios", None)
    if cache is None:
        cache = _local.scenarios = {}
    k = (source, features)
    if k not in cache:
        from reactionless.scenario import load_scenario

        if len(cache) >= 8:
            cache.clear()
        cache[k] = load_scenario(source, features=features)
    return cache[k]


def _line(text: str) -> str:
    return " ".join(str(text).split())


def run_one(
    scenario: str,
    features: int,
    seed: int,
    options: dict[str, Any],
    label: str | None = None,
    verify: bool = True,
) -> dict[str, Any]:
    """Plan one run and return its row (a plain dict, keys among :func:`columns`).

    ``scenario`` is a built-in name or a scenario file path (loaded here, in the worker);
    ``options`` are planner options (missing ones from the scenario); ``label`` is the
    ``scenario`` column (default: ``scenario``). With ``verify``, the plan is written to a
    temporary plan file, read back and re-checked by :func:`reactionless.verify.verify_plan`;
    a run is ``solved`` only when it succeeded and (with ``verify``) passed every check.
    Never raises for a failed run: an error becomes a row with status ``error``.
    """
    t0 = time.perf_counter()
    _limit_threads()
    label = label or scenario
    row: dict[str, Any] = {
        "scenario": label,
        "features": int(features),
        "seed": int(seed),
        "worker": f"{socket.gethostname()}:{os.getpid()}",
    }
    try:
        from reactionless.metrics import plan_summary
        from reactionless.planner import ImageSpaceRRT, PlannerOptions

        sc = _scenario(scenario, int(features))
        opts = PlannerOptions.from_dict(sc.options.to_dict() | dict(options))
        full = opts.to_dict()
        row["run_key"] = run_key(label, sc.n_features, seed, full)
        row.update({f"opt_{k}": getattr(opts, k) for k in full})
        result = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=seed)
        st = result.stats
        summ = plan_summary(result, sc.robot.arm_joints, len(sc.mounts), opts.dt)
        row.update(
            time=st.wall_time_s,
            graph_states=st.nodes,
            status=result.outcome.status,
            reason=_line(result.outcome.reason),
            iterations=st.iterations,
            nodes=st.nodes,
            path_nodes=summ["path_nodes"],
            settle_steps=st.settle_steps,
            total_base_reaction_rad=summ["total_base_reaction_rad"],
            min_mu=st.min_mu,
            best_distance=st.best_distance,
            wall_time_s=st.wall_time_s,
        )
        for c in REJECTION_CAUSES:
            row[f"rejections_{c}"] = int(st.rejections.get(c, 0))
        for i, e in enumerate(summ["final_feature_error_px"]):
            row[f"final_feature_error_px_cam{i + 1}"] = e
        for i, w in enumerate(summ["final_joint_velocity_norm"]):
            row[f"final_joint_velocity_norm_arm{i + 1}"] = w
        ok = result.outcome.status == "success"
        if verify:
            passed, failures = _verify(result, sc, opts)
            row["verified"] = passed
            row["verify_failures"] = failures
            ok = ok and passed
        row["solved"] = ok
    except Exception as exc:  # a result, not a crash: the row says what went wrong
        row.update(
            status="error",
            reason=_line(f"{type(exc).__name__}: {exc}"),
            solved=False,
            verified=False if verify else "",
        )
    row["run_time_s"] = time.perf_counter() - t0
    return row


def _verify(result, sc, opts) -> tuple[bool, str]:
    """The ``verify`` checks on the plan file the result would be written as (in memory)."""
    from reactionless.planfile import PlanFile
    from reactionless.verify import verify_plan

    try:
        verdict = verify_plan(PlanFile.from_result(result, sc.robot, sc.mounts, opts))
    except Exception as exc:
        return False, _line(f"verification error: {type(exc).__name__}: {exc}")
    failed = sorted({c.name for c in verdict.checks if not c.passed})
    return verdict.passed, ";".join(failed)


# -- the results file -----------------------------------------------------------------------------
class _Results:
    """The CSV results file: read what is there, append rows (one writer, flushed per row)."""

    def __init__(self, path: Path, header: list[str]):
        self.path = path
        self.dropped_partial = False
        self.existing: dict[str, dict[str, str]] = {}
        if path.suffix.lower() == ".parquet":
            raise CampaignError(
                f"--out {str(path)!r}: results are written as CSV (name it .csv); convert "
                "afterwards with pandas.read_csv(...).to_parquet(...)"
            )
        parent = path.parent if str(path.parent) else Path(".")
        if path.is_dir():
            raise CampaignError(f"--out {str(path)!r} is a directory")
        if not parent.is_dir():
            raise CampaignError(f"--out {str(path)!r}: folder {str(parent)!r} does not exist")
        self.header = header
        try:
            self.f = open(path, "a", newline="", encoding="utf-8")  # noqa: SIM115
        except OSError as exc:
            raise CampaignError(
                f"--out {str(path)!r}: cannot write: {exc.strerror or exc}"
            ) from exc
        self._lock()  # before reading: another campaign may be appending
        try:
            self._read(header)
        except BaseException:
            self.f.close()
            raise
        self.writer = csv.DictWriter(
            self.f, fieldnames=self.header, lineterminator="\n", extrasaction="ignore", restval=""
        )
        if self.f.tell() == 0:
            self.writer.writeheader()
            self.f.flush()

    def _read(self, header: list[str]) -> None:
        raw = self.path.read_bytes()
        if raw and not raw.endswith(b"\n"):  # a row cut short (the writer was killed mid-line)
            cut = raw.rfind(b"\n") + 1
            self.f.truncate(cut)
            self.f.seek(0, os.SEEK_END)
            raw = raw[:cut]
            self.dropped_partial = True
        if not raw:
            return
        try:
            reader = csv.DictReader(io.StringIO(raw.decode("utf-8"), newline=""))
            have = list(reader.fieldnames or [])
        except (UnicodeDecodeError, csv.Error) as exc:
            raise CampaignError(f"{self.path}: not a CSV results file ({exc})") from exc
        missing = [c for c in header if c not in have]
        if missing:
            raise CampaignError(
                f"{self.path}: not this campaign's results format (missing columns "
                f"{', '.join(missing[:5])}{' ...' if len(missing) > 5 else ''}); "
                "write to a new --out"
            )
        self.header = have
        for r in reader:
            k = r.get("run_key")
            if k and k not in self.existing:
                self.existing[k] = r

    def _lock(self) -> None:
        try:
            import fcntl
        except ImportError:  # not POSIX: no lock
            return
        try:
            fcntl.flock(self.f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            self.f.close()
            raise CampaignError(
                f"{self.path}: another campaign is writing this file (locked)"
            ) from exc

    def write(self, row: dict[str, Any]) -> None:
        self.writer.writerow({k: _cell(v) for k, v in row.items()})
        self.f.flush()

    def close(self) -> None:
        try:
            self.f.flush()
            os.fsync(self.f.fileno())
        except OSError:
            pass
        self.f.close()


def _cell(v: Any) -> Any:
    if isinstance(v, str):
        return _line(v)
    return v


# -- backends -------------------------------------------------------------------------------------
@contextmanager
def _single_thread_env() -> Iterator[None]:
    """Worker processes started meanwhile inherit one BLAS/OpenMP thread each."""
    old = {v: os.environ.get(v) for v in THREAD_VARS}
    os.environ.update(dict.fromkeys(THREAD_VARS, "1"))
    try:
        yield
    finally:
        for v, val in old.items():
            if val is None:
                os.environ.pop(v, None)
            else:
                os.environ[v] = val


class _Processes:
    """Local worker processes (``spawn``: fresh interpreters, one BLAS thread each)."""

    isolate = True  # a dead worker breaks the whole pool: retry suspects alone

    def __init__(self, workers: int):
        self.workers = workers
        self.pool: Any = None
        self.description = f"{workers} local process{'es' if workers != 1 else ''}"

    def start(self) -> None:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        self.pool = ProcessPoolExecutor(
            self.workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_init_local_worker,
        )

    def capacity(self) -> int:
        return self.workers

    def submit(self, fn: Callable, kwargs: dict, key: str, attempt: int):
        return self.pool.submit(fn, **kwargs)

    def wait(self, futures, timeout: float):
        from concurrent.futures import FIRST_COMPLETED, wait

        return wait(futures, timeout=timeout, return_when=FIRST_COMPLETED).done

    def wait_all(self, futures) -> None:
        from concurrent.futures import wait

        wait(futures)

    def broken(self, exc: BaseException) -> bool:
        from concurrent.futures.process import BrokenProcessPool

        return isinstance(exc, BrokenProcessPool)

    def restart(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)
        self.start()

    def close(self, kill: bool) -> None:
        if self.pool is None:
            return
        if kill:  # do not wait for running plans: stop them
            procs = list((getattr(self.pool, "_processes", None) or {}).values())
            for p in procs:
                try:
                    p.terminate()
                except Exception:
                    pass
            self.pool.shutdown(wait=False, cancel_futures=True)
            for p in procs:
                p.join(2)
        else:
            self.pool.shutdown(wait=True)
        self.pool = None


class _Dask:
    """A Dask distributed cluster: an existing scheduler, or a LocalCluster on 127.0.0.1."""

    isolate = False  # the scheduler reschedules the tasks of a dead worker itself

    def __init__(self, scheduler: str | None, workers: int):
        self.scheduler = scheduler
        self.workers = workers
        self.client: Any = None
        self.cluster: Any = None
        self.description = (
            f"Dask scheduler {scheduler}" if scheduler else f"Dask LocalCluster, {workers} workers"
        )

    def start(self) -> None:
        try:
            from distributed import Client, LocalCluster
        except ImportError as exc:  # pragma: no cover - a declared dependency
            raise CampaignError(
                "the Dask backend needs 'distributed' (pip install distributed)"
            ) from exc
        if self.scheduler:
            try:
                self.client = Client(self.scheduler, timeout="10s", set_as_default=False)
            except (OSError, TimeoutError, ValueError) as exc:
                why = _line(str(exc)) or type(exc).__name__
                raise CampaignError(f"--scheduler {self.scheduler}: cannot connect: {why}") from exc
        else:
            self.cluster = LocalCluster(
                n_workers=self.workers,
                threads_per_worker=1,
                host="127.0.0.1",
                dashboard_address=None,
                processes=True,
                silence_logs=logging.ERROR,
            )
            self.client = Client(self.cluster, set_as_default=False)

    def capacity(self) -> int:
        try:
            threads = sum(self.client.nthreads().values())
        except Exception:
            threads = 0
        return max(2 * threads, 2)

    def submit(self, fn: Callable, kwargs: dict, key: str, attempt: int):
        return self.client.submit(fn, **kwargs, key=f"reactionless-run-{key}-{attempt}", pure=False)

    def wait(self, futures, timeout: float):
        deadline = time.monotonic() + timeout
        while True:
            done = {f for f in futures if f.done()}
            if done or time.monotonic() >= deadline:
                return done
            time.sleep(min(0.02, timeout))

    def wait_all(self, futures) -> None:
        while not all(f.done() for f in futures):
            time.sleep(0.02)

    def broken(self, exc: BaseException) -> bool:
        return False

    def restart(self) -> None:  # pragma: no cover - never broken
        pass

    def close(self, kill: bool) -> None:
        if self.client is not None:
            try:
                self.client.close(timeout=5)
            except Exception:
                pass
        if self.cluster is not None:
            try:
                self.cluster.close(timeout=10)
            except Exception:
                pass
        self.client = self.cluster = None


def default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


# -- the driver -----------------------------------------------------------------------------------
@dataclass
class CampaignReport:
    """What a campaign did: counts, lost runs, and the per-group summary."""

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
    progress: bool = False,
    worker: Callable[..., dict[str, Any]] = run_one,
    poll_s: float = 0.1,
) -> CampaignReport:
    """Run every run of ``spec`` not yet in ``out`` and append its row there.

    ``backend``: ``"processes"`` (local processes, default) or ``"dask"`` (a LocalCluster on
    127.0.0.1 with ``workers`` single-threaded workers); ``scheduler`` (``tcp://host:port``)
    uses an existing Dask cluster instead. ``max_runs`` stops after that many new rows;
    ``should_stop`` is polled (stop submitting, keep the finished rows, stop the workers).
    ``worker`` is the run function (a top-level picklable function with :func:`run_one`'s
    signature).
    """
    if backend not in ("processes", "dask"):
        raise CampaignError(f"backend {backend!r}: expected 'processes' or 'dask'")
    if workers is not None and (not _is_int(workers) or workers < 1):
        raise CampaignError(f"--workers {workers!r}: expected an integer >= 1")
    if max_runs is not None and (not _is_int(max_runs) or max_runs < 0):
        raise CampaignError(f"--max-runs {max_runs!r}: expected an integer >= 0")
    stop = should_stop or (lambda: False)
    out = Path(out)
    results = _Results(out, columns(spec.n_cameras, spec.n_arms))
    by_key = {r.key: r for r in spec.runs}
    done: dict[str, tuple[bool, int | None, float | None]] = {}
    for k, r in results.existing.items():
        if k in by_key:
            done[k] = _outcome(r)
    todo = deque(r for r in spec.runs if r.key not in done)
    n_workers = workers or default_workers()
    if scheduler:
        be: _Processes | _Dask = _Dask(scheduler, n_workers)
    elif backend == "dask":
        be = _Dask(None, n_workers)
    else:
        be = _Processes(n_workers)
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
    bar = None
    try:
        if progress:
            from tqdm import tqdm

            bar = tqdm(
                total=len(spec.runs),
                initial=len(done),
                unit="run",
                file=sys.stderr,
                dynamic_ncols=True,
                leave=False,
            )
        if todo and not (max_runs == 0) and not stop():
            with _single_thread_env():
                _drive(spec, be, todo, results, done, report, stop, max_runs, bar, worker, poll_s)
    finally:
        if bar is not None:
            bar.close()
        results.close()
    report.groups = _groups(spec, done)
    return report


def _outcome(row: dict[str, Any]) -> tuple[bool, int | None, float | None]:
    """``(solved, nodes, wall_time_s)`` of a row, typed or as read from the CSV."""

    def num(v: Any, kind):
        try:
            x = kind(v)
        except (TypeError, ValueError):
            return None
        return x if isinstance(x, int) or math.isfinite(x) else None

    solved = row.get("solved")
    solved = solved is True or (isinstance(solved, str) and solved.strip().lower() == "true")
    return solved, num(row.get("nodes"), int), num(row.get("wall_time_s"), float)


def _drive(spec, be, todo, results, done, report, stop, max_runs, bar, worker, poll_s) -> None:
    attempts: Counter[str] = Counter()
    suspects: set[str] = set()
    inflight: dict[Any, Run] = {}
    written = 0
    killed = False

    def accept(run: Run, row: dict[str, Any]) -> None:
        nonlocal written
        if run.key in done:  # never twice
            return
        row = dict(row)
        row.update(run_key=run.key, scenario=run.scenario, features=run.features, seed=run.seed)
        results.write(row)
        done[run.key] = _outcome(row)
        written += 1
        report.completed += 1
        if bar is not None:
            bar.update(1)
            bar.set_postfix_str(
                f"solved={sum(d[0] for d in done.values())} lost={len(report.lost)}", refresh=False
            )

    def failed(run: Run, exc: BaseException) -> None:
        attempts[run.key] += 1
        if attempts[run.key] > spec.retries:
            suspects.discard(run.key)
            report.lost.append(
                {
                    "run_key": run.key,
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
                kwargs = {
                    "scenario": run.source,
                    "features": run.features,
                    "seed": run.seed,
                    "options": run.options,
                    "label": run.scenario,
                    "verify": spec.verify,
                }
                try:
                    fut = be.submit(worker, kwargs, run.key, attempts[run.key])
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
        gk = (r.scenario, r.features, r.group)
        g = groups.setdefault(
            gk,
            {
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


# -- the command ----------------------------------------------------------------------------------
def summary_table(report: CampaignReport) -> str:
    """The end-of-campaign table: one line per scenario x features x option combination."""
    head = ["scenario", "features", *report.grid_keys, "runs", "success", "median nodes"]
    head.append("median wall time [s]")
    rows = []
    for g in report.groups:
        rate = "-" if g["success_rate"] is None else f"{100 * g['success_rate']:.0f}%"
        mn = "-" if g["median_nodes"] is None else f"{g['median_nodes']:g}"
        mw = "-" if g["median_wall_time_s"] is None else f"{g['median_wall_time_s']:.3g}"
        runs = f"{g['runs']}" if g["runs"] == g["expected"] else f"{g['runs']}/{g['expected']}"
        vals = [
            g["scenario"],
            str(g["features"]),
            *(f"{g['options'][k]}" for k in report.grid_keys),
        ]
        rows.append([*vals, runs, rate, mn, mw])
    widths = [
        max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(head)
    ]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True)).rstrip()]
    for r in rows:
        lines.append("  ".join(v.ljust(w) for v, w in zip(r, widths, strict=True)).rstrip())
    return "\n".join(lines)
