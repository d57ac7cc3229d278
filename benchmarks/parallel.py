"""Environment steps per second: a 2-worker ParallelEnv against one worker, side by side.

Both run the same full episodes of the default window (one per worker's demand seed) with
random limits, warmed up before the timing: the single environment one after the other,
the ParallelEnv all at once. One step of the ParallelEnv is a step of each worker.
Target: speedup >= 1.7.
"""

from __future__ import annotations

import argparse

import torch

from benchmarks.common import parse_args, timed, write_result
from dvs_rg.envs.merge_env import make_env, make_parallel_env
from dvs_rg.sim.config import SimConfig


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    args = parse_args(parser, "parallel", argv)
    config = SimConfig()
    steps = config.steps_per_episode
    seeds = [args.seed + i for i in range(args.workers)]
    torch.manual_seed(args.seed)

    # one worker runs the same episodes (one per demand seed) one after the other
    single = make_env(config, demand_seeds=seeds, seed=args.seed)
    for s in seeds:
        single.base_env.session.episode_command(s)  # warm-ups outside the timing
    single_s = sum(timed(lambda: single.rollout(steps)) for _ in seeds) / len(seeds)
    single.close()

    parallel = make_parallel_env(config, num_workers=args.workers, demand_seeds=seeds, seed=args.seed)
    try:
        parallel.reset()  # starts the workers and warms up their demand
        parallel_s = timed(lambda: parallel.rollout(steps))
    finally:
        parallel.close()
    single_sps = steps / single_s
    parallel_sps = args.workers * steps / parallel_s
    write_result(
        "parallel",
        {
            "workers": args.workers,
            "steps_per_worker": steps,
            "single_env_steps_per_s": round(single_sps, 2),
            "parallel_env_steps_per_s": round(parallel_sps, 2),
            "speedup": round(parallel_sps / single_sps, 3),
            "target_speedup": 1.7,
        },
        args,
    )


if __name__ == "__main__":
    main()
