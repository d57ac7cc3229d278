"""How long a crashed or a hung SUMO worker takes to be detected in the 2-worker env.

Killed: SIGKILL one worker between steps, then time the next ``step`` until it raises
"worker N dead". Hung: SIGSTOP one worker and time the step until it raises "worker N
hung" (``--pipe-timeout`` seconds; the default for training is ``env.pipe_timeout`` = 120).
"""

from __future__ import annotations

import argparse
import os
import signal
import time

import torch

from benchmarks.common import median, parse_args, write_result
from dvs_rg.envs.merge_env import make_parallel_env
from dvs_rg.envs.parallel import failed_workers
from dvs_rg.sim.config import SimConfig


def _detect(sig: int, pipe_timeout: float) -> float:
    env = make_parallel_env(SimConfig(window_end=3120), num_workers=2, seed=8, pipe_timeout=pipe_timeout)
    pid = None
    try:
        td = env.reset()
        pid = env.base_env._workers[1].pid
        os.kill(pid, sig)
        td["action"] = torch.full((2, 5), 25.0)
        start = time.monotonic()
        try:
            env.step(td)
        except RuntimeError as exc:
            assert failed_workers(exc) is not None, exc
            return time.monotonic() - start
        raise AssertionError("the fault went unnoticed")
    finally:
        env.base_env.kill_workers()
        env.close(raise_if_closed=False)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--pipe-timeout", type=float, default=5.0)
    args = parse_args(parser, "worker_faults", argv)
    killed = [_detect(signal.SIGKILL, args.pipe_timeout) for _ in range(args.rounds)]
    hung = [_detect(signal.SIGSTOP, args.pipe_timeout) for _ in range(args.rounds)]
    write_result(
        "worker_faults",
        {
            "killed_detect_s_median": round(median(killed), 4),
            "killed_detect_s": [round(v, 4) for v in killed],
            "pipe_timeout_s": args.pipe_timeout,
            "hung_detect_s_median": round(median(hung), 3),
            "hung_detect_s": [round(v, 3) for v in hung],
        },
        args,
    )


if __name__ == "__main__":
    main()
