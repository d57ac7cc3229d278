"""Where independent episodes run: in this process, in a local process pool, or as Ray tasks.

An evaluation or headroom episode depends only on its task (controller, scenario, seed),
so the three give the same rows in the same order. Ray is an optional extra
(``pip install -e '.[ray]'``); ``address`` is ``"local"`` for a Ray instance started here
(or the one this process already joined) or a cluster's address (``ray://HOST:10001`` or
``HOST:6379``, as ``ray.init`` takes it).
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from dvs_rg.core.errors import ConfigError, WorkerFailure
from dvs_rg.core.processes import environment, pool_initializer, worker_context

LOCAL = "local"


class WorkerPoolLost(WorkerFailure):
    """The episode pool's workers died more often than its restarts allow."""


def ray_module(what: str = "--ray"):
    """``ray``, or a clear error that ``what`` (the option as typed) needs the extra."""
    try:
        import ray
    except ImportError:
        ray = None
    if not hasattr(ray, "remote"):  # absent, or a stray folder named ray (Ray's /tmp/ray) on the path
        raise ConfigError(f"{what} needs Ray: install the extra with pip install -e '.[ray]'")
    return ray


def init_ray(address: str | None) -> None:
    """Join ``address`` (``"local"``: start or reuse a local instance) unless already joined."""
    ray = ray_module()
    if ray.is_initialized():
        return
    kwargs: dict[str, Any] = {"log_to_driver": False, "include_dashboard": False}
    if address not in (None, LOCAL):
        kwargs["address"] = address
    try:
        ray.init(**kwargs)
    except ConnectionError as exc:
        raise ConfigError(f"--ray {address}: no Ray cluster answers there ({exc})") from None


class TaskRunner:
    """Runs independent tasks, in order: serially, in ``jobs`` worker processes kept across
    calls (:mod:`dvs_rg.core.processes`; starting them costs seconds), or as Ray tasks of
    ``cpus`` CPUs each on the cluster at ``ray_address``.

    ``cpus=0`` is for tasks that run while the caller's own Ray actors hold the CPUs and
    idle (a run validating between iterations): at most ``jobs`` of them are in flight.
    """

    def __init__(self, jobs: int = 1, ray_address: str | None = None, cpus: float = 1.0, max_restarts: int = 2) -> None:
        self.jobs = jobs
        self.ray_address = ray_address
        self.cpus = cpus
        #: Pool restarts allowed over this runner's life, and those used.
        self.max_restarts = max_restarts
        self.restarts = 0
        self._pool: ProcessPoolExecutor | None = None

    @property
    def in_process(self) -> bool:
        """Whether tasks run here, one after another."""
        return self.ray_address is None and self.jobs <= 1

    def map(self, fn: Callable, tasks: Sequence) -> list:
        """``[fn(t) for t in tasks]``, wherever this runner runs them."""
        return list(self.imap(fn, tasks))

    def imap(self, fn: Callable, tasks: Sequence) -> Iterator:
        """``fn(t)`` for each task, yielded in order as soon as it is done (a caller can keep
        each result before the next arrives)."""
        tasks = list(tasks)
        if self.ray_address is not None:
            init_ray(self.ray_address)
            ray = ray_module()
            remote = ray.remote(num_cpus=self.cpus, max_retries=2)(fn)  # a lost node's tasks run again
            wave = max(len(tasks) if self.cpus > 0 else self.jobs, 1)
            for start in range(0, len(tasks), wave):
                refs = [remote.remote(t) for t in tasks[start : start + wave]]
                for ref in refs:
                    yield ray.get(ref)
            return
        if self.in_process or len(tasks) <= 1:
            for t in tasks:
                yield fn(t)
            return
        yield from self._pool_imap(fn, tasks)

    def _pool_imap(self, fn: Callable, tasks: list) -> Iterator:
        """The process pool's ``imap``: a worker that dies (killed, out of memory) breaks the
        pool; it is then started afresh and the tasks not yet yielded run again (each depends
        only on itself), up to ``max_restarts`` times, then :class:`WorkerPoolLost`."""
        done = 0
        while done < len(tasks):
            if self._pool is None:
                self._pool = ProcessPoolExecutor(
                    self.jobs, mp_context=worker_context(), initializer=pool_initializer, initargs=environment()
                )
            futures = [self._pool.submit(fn, t) for t in tasks[done:]]
            try:
                for future in futures:
                    result = future.result()
                    done += 1
                    yield result
            except BrokenProcessPool as exc:
                self._pool.shutdown(wait=False, cancel_futures=True)
                self._pool = None
                left = len(tasks) - done
                if self.restarts >= self.max_restarts:
                    raise WorkerPoolLost(
                        f"a worker process of the episode pool died ({self.restarts} restart(s) used of "
                        f"max_restarts={self.max_restarts}); {left} of {len(tasks)} tasks were left"
                    ) from exc
                self.restarts += 1
                print(f"[dvs_rg] a worker process of the episode pool died; restarting the pool "
                      f"({self.restarts}/{self.max_restarts}) and repeating its {left} unfinished tasks",
                      file=sys.stderr, flush=True)  # fmt: skip

    def terminate(self) -> None:
        """Stop soon (Ctrl-C, a failed task): the tasks not started are cancelled and the
        running ones finish (pool processes ignore Ctrl-C), so no process is killed under
        the pool's feeder threads, whose errors on cancelled work were tracebacks."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def close(self) -> None:
        """Stop the process pool (a later :meth:`map` starts a new one)."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None

