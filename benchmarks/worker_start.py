"""Starting worker processes: ``spawn`` against a forkserver that imported torch once.

Each round runs one fresh Python process per start method (``DVS_RG_START_METHOD``),
alternating, and times in it: a two-worker SUMO ParallelEnv started and reset, closed, then
started and reset again (as a restart or a second environment in the same process does),
and the first map of a two-process episode pool (:class:`~dvs_rg.core.distributed.TaskRunner`).
``start_to_first_env_s`` counts from the process's first line, its own imports included.
``forkserver_early`` starts the server before those imports
(:func:`~dvs_rg.core.processes.start_server`, as ``python -m dvs_rg.train`` does), so that
the server imports torch beside the process rather than after it.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

from benchmarks.common import median, parse_args, write_result

METHODS = ("spawn", "forkserver", "forkserver_early")
STEPS = ("first_env_s", "second_env_s", "first_pool_map_s", "start_to_first_env_s")


def _threads(_: int) -> int:
    import torch

    return torch.get_num_threads()


def child(early: bool) -> dict[str, float]:
    """The timings of one process (run with ``--child``; ``--early``: the server first)."""
    begin = time.perf_counter()
    if early:
        from dvs_rg.core.processes import start_server

        start_server()
    from dvs_rg.core.distributed import TaskRunner
    from dvs_rg.envs.merge_env import make_parallel_env
    from dvs_rg.sim.config import SimConfig

    config = SimConfig(window_begin=3000, window_end=3120)
    found = {}
    for name in STEPS[:2]:
        start = time.perf_counter()
        env = make_parallel_env(config, num_workers=2)
        env.reset()
        found[name] = time.perf_counter() - start
        found.setdefault("start_to_first_env_s", time.perf_counter() - begin)
        env.close()
    runner = TaskRunner(jobs=2)
    start = time.perf_counter()
    assert runner.map(_threads, [0, 1]) == [1, 1]  # OMP_NUM_THREADS=1 reached the workers
    found["first_pool_map_s"] = time.perf_counter() - start
    runner.close()
    return found


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    if argv is None and "--child" in sys.argv:
        print(json.dumps(child("--early" in sys.argv)))
        return
    args = parse_args(parser, "worker_start", argv)
    runs: dict[str, list[dict[str, float]]] = {m: [] for m in METHODS}
    for _ in range(args.rounds):
        for method in METHODS:
            start, early = method.removesuffix("_early"), method.endswith("_early")
            env = {**os.environ, "DVS_RG_START_METHOD": start, "OMP_NUM_THREADS": "1"}
            child_cmd = [sys.executable, "-m", "benchmarks.worker_start", "--child", *(["--early"] if early else [])]
            proc = subprocess.run(child_cmd, env=env,
                                  capture_output=True, text=True, check=True)  # fmt: skip
            runs[method].append(json.loads(proc.stdout.strip().splitlines()[-1]))
    result: dict[str, object] = {"rounds": args.rounds, "workers": 2}
    for method in METHODS:
        for step in STEPS:
            result[f"{method}_{step}"] = round(median([r[step] for r in runs[method]]), 2)
    for step in STEPS:
        result[f"spawn_over_forkserver_{step}"] = round(result[f"spawn_{step}"] / result[f"forkserver_{step}"], 1)
    step = "start_to_first_env_s"
    result[f"forkserver_over_early_{step}"] = round(result[f"forkserver_{step}"] / result[f"forkserver_early_{step}"], 2)
    write_result("worker_start", result, args)


if __name__ == "__main__":
    main()
