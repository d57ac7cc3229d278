"""One full episode of the environment (random limits) against plain libsumo, side by side.

Plain: libsumo started from the same warm-up state on the same network and routes, stepped
through the same window with no control and no readings. Environment: the TorchRL
``MergeEnv`` with lane-node features, reset and rolled out to the window's end with random
limits (lane readings, in-process TTC, reward and every metric). Rounds alternate the two;
the ratio is of the medians. Target: ratio <= 1.25.
"""

from __future__ import annotations

import argparse

import torch

from benchmarks.common import median, parse_args, timed, write_result
from dvs_rg.envs.merge_env import make_env
from dvs_rg.sim.binaries import import_libsumo
from dvs_rg.sim.config import SimConfig


def plain_episode(command: list[str], end: int) -> None:
    lib = import_libsumo()
    lib.start(command)
    while lib.simulation.getTime() < end:
        lib.simulationStep()
    lib.close()


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0, help="demand seed of every episode")
    args = parse_args(parser, "env_overhead", argv)
    config = SimConfig()
    env = make_env(config, demand_seeds=[args.seed], seed=args.seed)
    command = env.base_env.session.episode_command(args.seed)  # warms up outside the timing
    torch.manual_seed(args.seed)
    env_times, plain_times = [], []
    steps = 0
    for _ in range(args.rounds):
        env_times.append(timed(lambda: env.rollout(10_000)))
        env.base_env.session.close()
        plain_times.append(timed(lambda: plain_episode(command, config.window_end)))
    steps = env.rollout(10_000).batch_size[0]
    env.close()
    env_s, plain_s = median(env_times), median(plain_times)
    write_result(
        "env_overhead",
        {
            "window": [config.window_begin, config.window_end],
            "control_interval_s": config.control_interval,
            "decisions_per_episode": int(steps),
            "rounds": args.rounds,
            "env_episode_s": round(env_s, 3),
            "plain_libsumo_s": round(plain_s, 3),
            "env_episode_s_all": [round(t, 3) for t in env_times],
            "plain_libsumo_s_all": [round(t, 3) for t in plain_times],
            "ratio": round(env_s / plain_s, 3),
            "target_ratio": 1.25,
        },
        args,
    )


if __name__ == "__main__":
    main()
