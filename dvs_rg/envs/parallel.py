"""Batched SUMO workers: a ParallelEnv that does not spin a core while SUMO runs."""

from __future__ import annotations

import re
import time

from torchrl.envs import ParallelEnv

from dvs_rg.config.schemas import EnvConfig
from dvs_rg.core.processes import start_method, worker_context

#: The messages of a dead worker (torchrl's) and of a hung one (ours, below).
_WORKER_FAILURE = re.compile(r"worker (\d+(?:, \d+)*) (dead|hung)")


def failed_workers(exc: BaseException) -> tuple[list[int], str] | None:
    """The worker indices and "dead"/"hung" named by a ParallelEnv error, or None."""
    match = _WORKER_FAILURE.search(str(exc))
    if match is None:
        return None
    return [int(i) for i in match.group(1).split(", ")], match.group(2)


class SumoParallelEnv(ParallelEnv):
    """torchrl's ParallelEnv, waiting for its workers by polling with short sleeps.

    torchrl's parent process spin-polls the workers' shared-memory done flags, which is
    right for microsecond steps but takes a whole core: on a 2-core machine it leaves one
    core for two SUMO workers (measured: 0.78x one worker). A control interval takes tens
    of milliseconds, so sleeping ``poll_interval`` between polls costs under 1 %.
    A dead worker is detected within ``liveness_every`` polls (about 10 ms), and a hung one
    after ``BATCHED_PIPE_TIMEOUT`` seconds (torchrl's default is 10000 s; a control interval
    takes well under a second and a reset with a cold warm-up a few seconds). The workers
    start as :mod:`dvs_rg.core.processes` says (a forkserver by default).
    """

    poll_interval: float = 0.0005
    liveness_every: int = 20
    pipe_timeout: float = EnvConfig.pipe_timeout  # the one home of its default

    def __init__(self, *args, **kwargs) -> None:
        worker_context()  # the forkserver's preload, set before its first worker starts
        kwargs.setdefault("mp_start_method", start_method())
        super().__init__(*args, **kwargs)

    def _start_workers(self) -> None:
        super()._start_workers()
        self.BATCHED_PIPE_TIMEOUT = self.pipe_timeout  # torchrl sets its global default here

    def _wait_for_workers(self, workers_range) -> None:
        if not self._use_buffers:
            return super()._wait_for_workers(workers_range)
        flags, index = self._shm_done_flags, self._worker_indices
        timeout = self.BATCHED_PIPE_TIMEOUT
        start = time.monotonic()
        polls = 0
        while True:
            if all(flags[index[i]] for i in workers_range):
                for i in workers_range:
                    flags[index[i]] = 0
                return None
            time.sleep(self.poll_interval)
            polls += 1
            if polls % self.liveness_every:
                continue
            if time.monotonic() - start > timeout:
                silent = [i for i in workers_range if not flags[index[i]]]
                raise RuntimeError(
                    f"Failed to run all workers within the {timeout} sec time limit "
                    f"(BATCHED_PIPE_TIMEOUT): worker {', '.join(map(str, silent))} hung (no answer)."
                )
            for i in workers_range:
                if not flags[index[i]] and not self._workers[i].is_alive():
                    try:
                        self._shutdown_workers()
                    finally:
                        raise RuntimeError(f"Cannot proceed, worker {i} dead.")

    def worker_processes(self) -> list:
        """The worker processes; none when the env is closed (torchrl then refuses access)."""
        try:
            return list(self.__dict__.get("_workers") or [])
        except RuntimeError:
            return []

    def kill_workers(self) -> None:
        """SIGKILL every worker still alive (a hung one ignores the polite close); workers
        already shut down (their process objects closed) are skipped."""
        for worker in self.worker_processes():
            try:
                if worker.is_alive():
                    worker.kill()
                worker.join(timeout=5.0)
            except ValueError:  # "process object is closed": torchrl shut it down already
                continue

    def close(self, *, raise_if_closed: bool = True) -> None:
        """Close the workers; one that already died is not an error here (it was reported
        where it died, and a ``finally: env.close()`` must not mask that report)."""
        try:
            super().close(raise_if_closed=raise_if_closed)
        except RuntimeError as exc:
            if "process failed" not in str(exc):
                raise
