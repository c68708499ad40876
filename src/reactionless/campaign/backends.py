"""Where runs execute: local worker processes (``concurrent.futures``, spawned), a Dask
``LocalCluster`` bound to 127.0.0.1, or an existing Dask distributed scheduler. Each backend
submits a top-level function with keyword arguments and hands back futures; the driver
(:mod:`reactionless.campaign.driver`) does the rest."""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from reactionless.campaign.worker import THREAD_VARS, init_local_worker
from reactionless.errors import CampaignError

__all__ = ["Backend", "LocalProcesses", "DaskCluster", "make_backend", "default_workers"]


def _line(text: str) -> str:
    return " ".join(str(text).split())


@contextmanager
def single_thread_env() -> Iterator[None]:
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


#: modules a fork server of one-run processes imports once (its children start with them)
PRELOAD = ("reactionless.campaign.worker", "reactionless.scenario", "reactionless.planner")


class LocalProcesses:
    """Local worker processes (``spawn``: fresh interpreters, one BLAS thread each).

    ``one_run_per_process``: every run gets a new process (``max_tasks_per_child = 1``), forked
    from a fork server that has imported :data:`PRELOAD` (and ``extra_preload``) once, so that
    a run starts in a process where no library has drawn a random number yet (OMPL's
    ``RNG.setSeed`` only takes effect before its first random number)."""

    isolate = True  # a dead worker breaks the whole pool: retry suspects alone

    def __init__(
        self, workers: int, one_run_per_process: bool = False, extra_preload: tuple[str, ...] = ()
    ):
        self.workers = workers
        self.one_run = one_run_per_process
        self.preload = PRELOAD + tuple(extra_preload)
        self.pool: Any = None
        self.description = f"{workers} local process{'es' if workers != 1 else ''}" + (
            " (one run per process)" if one_run_per_process else ""
        )

    def start(self) -> None:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        if self.one_run:
            ctx = multiprocessing.get_context("forkserver")
            ctx.set_forkserver_preload(list(self.preload))
            self.pool = ProcessPoolExecutor(
                self.workers, mp_context=ctx, initializer=init_local_worker, max_tasks_per_child=1
            )
            return
        self.pool = ProcessPoolExecutor(
            self.workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=init_local_worker,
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


class DaskCluster:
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


Backend = LocalProcesses | DaskCluster


def make_backend(
    backend: str,
    workers: int | None,
    scheduler: str | None,
    one_run_per_process: bool = False,
    extra_preload: tuple[str, ...] = (),
) -> Backend:
    """``scheduler`` (an address) wins; else ``backend`` ``"processes"`` or ``"dask"`` (a
    LocalCluster of ``workers`` single-threaded processes on 127.0.0.1). ``one_run_per_process``
    (local processes only; see :class:`LocalProcesses`)."""
    if backend not in ("processes", "dask"):
        raise CampaignError(f"backend {backend!r}: expected 'processes' or 'dask'")
    n = workers or default_workers()
    if scheduler:
        return DaskCluster(scheduler, n)
    if backend == "dask":
        return DaskCluster(None, n)
    return LocalProcesses(n, one_run_per_process, extra_preload)
