"""The episode runner: one episode per demand seed, deterministic, for any method.

:func:`run_episodes` runs a policy (a module, a controller factory, or None for no control)
on an environment built like evaluation's (:func:`episode_env`); :func:`run_all` runs every
method on every seed here, in processes or as Ray tasks (:class:`~dvs_rg.core.distributed.TaskRunner`),
with an optional :class:`~dvs_rg.rollout.journal.EpisodeJournal` that keeps each finished episode.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

from dvs_rg.algorithms.base_controller import configure
from dvs_rg.algorithms.baselines import no_control_policy
from dvs_rg.config.metric_registry import COLUMNS
from dvs_rg.config.schemas import EnvConfig, FaultConfig
from dvs_rg.core.distributed import TaskRunner
from dvs_rg.envs.faults import LaneSensorFaults
from dvs_rg.envs.merge_env import make_env
from dvs_rg.rollout.action_path import exact_actor
from dvs_rg.rollout.journal import EpisodeJournal, episode_key
from dvs_rg.sim.jams import jam_fields


def episode_env(env_cfg: EnvConfig, seeds: list[int], faults: FaultConfig | None = None) -> EnvBase:
    env = make_env(env_cfg.sim, demand_seeds=seeds, seed=0)
    return configure(env, env_cfg, training=False, faults=faults or FaultConfig())


def episode_policy(policy, env):
    """What ``env`` runs for a method's ``policy``: no control for None, a module on the exact
    action path, or what a factory builds on ``env``."""
    if policy is None:
        return no_control_policy(env)
    if isinstance(policy, torch.nn.Module):
        return exact_actor(policy, env)
    return policy(env)


def run_episodes(
    policy,
    env_cfg: EnvConfig,
    seeds: list[int],
    speeds: list | None = None,
    faults: FaultConfig | None = None,
    on_episode: Callable[[dict, np.ndarray], None] | None = None,
) -> list[dict]:
    """One episode per seed. ``policy`` is a module (run deterministically), ``None`` for no
    control, or a function of the environment that returns a policy (``rule_policy``).
    ``env_cfg`` gives the simulation and the action path (shared limit, limit steps);
    ``faults`` a sensor-fault profile (default none). With ``speeds`` the lane speeds
    ``[decisions, lanes]`` of each episode are appended; ``on_episode(row, speeds)`` is
    called as each episode ends."""
    sim = env_cfg.sim
    env = episode_env(env_cfg, seeds, faults)
    rows = []
    try:
        policy = episode_policy(policy, env)
        for seed in seeds:
            seed_faults(env, faults, seed)
            with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
                td = env.rollout(sim.steps_per_episode, policy=policy)
            if speeds is not None:
                speeds.append(td["next", "lane_speed"].numpy())
            metrics = td["next", "metrics"]
            final = metrics[-1]
            row = {"seed": seed, "return": float(td["next", "reward"].sum())}
            row.update({k: float(final[k]) for k in COLUMNS if k != "return"})
            row["teleports"] = float(final["teleports"])  # for waiting (time_to_teleport > 0) or other causes
            row.update(jam_fields(metrics["trips"].flatten().tolist(), metrics["tst"].flatten().tolist(),
                                  sim.control_interval, sim.window_begin))  # fmt: skip
            rows.append(row)
            if on_episode is not None:
                on_episode(row, td["next", "lane_speed"].numpy())
    finally:
        env.close()
    return rows


def seed_faults(env: EnvBase, faults: FaultConfig | None, seed: int) -> None:
    """Seed the sensor faults of ``env`` for the episode on demand ``seed``: each episode's
    faults depend on its seed only, not on the episodes before it (evaluation, replay)."""
    for t in env.transform:
        if isinstance(t, LaneSensorFaults):
            t.generator.manual_seed(fault_seed(faults.seed if faults else 0, seed))


def fault_seed(profile_seed: int, demand_seed: int) -> int:
    """The fault generator's seed for one episode."""
    return int(np.random.SeedSequence([profile_seed, demand_seed]).generate_state(1)[0])


def run_episode(task: tuple) -> tuple[dict, np.ndarray]:
    """One evaluation episode (a picklable unit of work for ``--jobs``)."""
    policy, env_cfg, seed, faults = task
    speeds: list = []
    row = run_episodes(policy, env_cfg, [seed], speeds, faults)[0]
    return row, speeds[0]


def task_keys(methods: list, seeds: list[int], faults: FaultConfig | None) -> list[str]:
    """The journal key of every method's episode on every seed, in :func:`run_all`'s order."""
    return [episode_key(name, policy, env_cfg, seed, faults) for name, _, policy, env_cfg in methods for seed in seeds]


def run_all(
    methods: list,
    seeds: list[int],
    faults: FaultConfig | None,
    jobs: int = 1,
    ray: str | None = None,
    runner: TaskRunner | None = None,
    journal: EpisodeJournal | None = None,
) -> list:
    """``[(row, speeds)]`` for every method and seed, in order; in this process, in ``jobs``
    processes, or as Ray tasks on the cluster at ``ray`` ("local": a local instance); or
    wherever ``runner`` runs them (a pool kept across calls). Each episode depends only on
    its method and seed, so all give the same rows. With ``journal`` the episodes it holds
    are not run again and each new one is added to it as it ends."""
    own = runner is None
    runner = TaskRunner(jobs, ray) if own else runner
    tasks = [(name, policy, env_cfg, seed) for name, _, policy, env_cfg in methods for seed in seeds]
    keys = task_keys(methods, seeds, faults)
    results: list = [journal.done.get(k) if journal else None for k in keys]
    todo = [i for i, r in enumerate(results) if r is None]

    def keep(i: int, row: dict, speeds: np.ndarray) -> None:
        results[i] = (row, speeds)
        if journal is not None:
            journal.add(keys[i], row, speeds)

    try:
        if runner.in_process:  # one environment for all the seeds of a method
            for start in range(0, len(tasks), len(seeds)):
                mine = [i for i in todo if start <= i < start + len(seeds)]
                if not mine:
                    continue
                _, policy, env_cfg, _ = tasks[start]
                pending = iter(mine)
                run_episodes(policy, env_cfg, [tasks[i][3] for i in mine], None, faults,
                             on_episode=lambda row, speeds, pending=pending: keep(next(pending), row, speeds))  # fmt: skip
        else:
            work = [(tasks[i][1], tasks[i][2], tasks[i][3], faults) for i in todo]
            for i, (row, speeds) in zip(todo, runner.imap(run_episode, work), strict=True):
                keep(i, row, speeds)
    except BaseException:
        runner.terminate()  # Ctrl-C or a failure: no pool process goes on working
        raise
    finally:
        if own:
            runner.close()
    return results
