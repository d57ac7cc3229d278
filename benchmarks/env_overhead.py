"""One full episode of the environment (random limits) against plain libsumo, side by side.

Plain: libsumo started from the same warm-up state on the same network and routes, stepped
through the same window with no control and no readings. Environment: the TorchRL
``MergeEnv`` with lane-node features, reset and rolled out to the window's end with random
limits (lane readings, in-process TTC, reward and every metric). Rounds alternate the
environment with the compiled per-second readings (``dvs_rg.sim.native``, the default), the
environment with the Python readings, and plain libsumo; the ratio is of the medians
(target: ratio <= 1.25). Random limits congest the merge more than no control does, so the
ratio also counts SUMO's own extra work; ``over_its_sumo`` is each episode's wall time over
its own time inside ``simulationStep``, and ``readings_s`` its time reading SUMO.
"""

from __future__ import annotations

import argparse

import torch

from benchmarks.common import median, parse_args, timed, write_result
from dvs_rg.core.binaries import import_libsumo
from dvs_rg.envs.merge_env import make_env
from dvs_rg.sim.config import SimConfig

READINGS = ("native", "python")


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
    envs = {}
    for readings in READINGS:
        envs[readings] = make_env(config, demand_seeds=[args.seed], seed=args.seed)
        envs[readings].base_env.session.readings = readings
    command = envs["native"].base_env.session.episode_command(args.seed)  # warms up outside the timing
    times: dict[str, list[float]] = {name: [] for name in (*READINGS, "plain")}
    parts: dict[str, list[tuple[float, float]]] = {name: [] for name in READINGS}
    for _ in range(args.rounds):
        for readings, env in envs.items():
            torch.manual_seed(args.seed)  # the same random limits for both passes
            times[readings].append(timed(lambda env=env: env.rollout(10_000)))
            session = env.base_env.session
            parts[readings].append((session.sumo_wall_s, session.readings_wall_s))
            session.close()
        times["plain"].append(timed(lambda: plain_episode(command, config.window_end)))
    steps = envs["native"].rollout(10_000).batch_size[0]
    if envs["native"].base_env.session._native is None:
        raise RuntimeError("the compiled readings did not load: see the warning above")
    for env in envs.values():
        env.close()
    env_s, plain_s = median(times["native"]), median(times["plain"])
    passes = {
        readings: {
            "episode_s": round(median(times[readings]), 3),
            "episode_s_all": [round(t, 3) for t in times[readings]],
            "readings_s": round(median([r for _, r in parts[readings]]), 3),
            "over_its_sumo": round(
                median([t / s for t, (s, _) in zip(times[readings], parts[readings], strict=True)]), 3
            ),
        }
        for readings in READINGS
    }
    write_result(
        "env_overhead",
        {
            "window": [config.window_begin, config.window_end],
            "control_interval_s": config.control_interval,
            "decisions_per_episode": int(steps),
            "rounds": args.rounds,
            "env_episode_s": round(env_s, 3),
            "plain_libsumo_s": round(plain_s, 3),
            "plain_libsumo_s_all": [round(t, 3) for t in times["plain"]],
            "ratio": round(env_s / plain_s, 3),
            "target_ratio": 1.25,
            "readings": passes,
            "readings_speedup": round(passes["python"]["readings_s"] / passes["native"]["readings_s"], 2),
        },
        args,
    )


if __name__ == "__main__":
    main()
