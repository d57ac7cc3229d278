"""Where independent tasks run: serially, or in a process pool kept across calls."""

from __future__ import annotations

import os

from dvs_rg.core.distributed import TaskRunner


def _pid(_: object) -> int:
    return os.getpid()


def test_a_runner_keeps_its_processes_across_calls_until_closed():
    runner = TaskRunner(jobs=2)
    try:
        first = set(runner.map(_pid, range(6)))
        second = set(runner.map(_pid, range(6)))
    finally:
        runner.close()
    assert os.getpid() not in first
    # The same processes: at most `jobs` of them over both calls, never a new spawn per call
    # (each imports torch). The first call may have used only one, if the other started late.
    assert len(first | second) <= runner.jobs
    try:
        again = set(runner.map(_pid, range(6)))
    finally:
        runner.close()
    assert not again & (first | second)  # closed: a later call starts new ones


def test_results_keep_the_order_of_the_tasks():
    runner = TaskRunner(jobs=2)
    try:
        assert runner.map(abs, [-3, 1, -2]) == [3, 1, 2]
    finally:
        runner.close()
    assert TaskRunner(jobs=1).map(abs, [-3, 1, -2]) == [3, 1, 2]  # serially, in this process
