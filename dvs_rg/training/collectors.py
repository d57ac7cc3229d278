"""Rollout workers that run their own policy copy: local processes or Ray actors.

``env.collector`` picks how a run collects its ``env.num_workers`` episodes an iteration:

- ``parallel`` (default): one ParallelEnv of SUMO workers, stepped from the parent, which
  runs the policy on the stacked observations (the fault handling of
  :mod:`dvs_rg.envs.parallel`).
- ``processes``: torchrl's ``MultiSyncCollector``. Each worker process holds one SUMO
  environment and a copy of the policy and collects its episodes alone; the parent only
  receives the batch, so nothing waits on a step's round trip. The processes start as
  :mod:`dvs_rg.core.processes` says, unless the program set a start method of its own.
- ``ray``: torchrl's ``RayCollector`` with the same workers as Ray actors of one CPU each,
  on a local instance or on a cluster (``env.ray_address``).

In ``processes`` and ``ray`` worker ``w`` samples its actions from its own seed
(:meth:`IterationSeeds.worker_sampling`) and runs the demand a ParallelEnv's worker ``w``
would (:meth:`IterationSeeds.worker_demand`), so a run's batches do not depend on where its
workers ran. ``parallel`` samples every worker's actions from the parent's one generator,
so its batches differ from theirs in the exploration noise only.
"""

from __future__ import annotations

import multiprocessing
from functools import partial

import torch
from torchrl.collectors import Collector, MultiSyncCollector

from dvs_rg.algorithms.base_controller import configure
from dvs_rg.config.schemas import EnvConfig
from dvs_rg.core.processes import start_method, worker_call, worker_context
from dvs_rg.envs.merge_env import make_env
from dvs_rg.training.seeding import IterationSeeds


def worker_env(env_cfg: EnvConfig, seed: int):
    """One training environment as a worker builds it (a picklable factory)."""
    env = make_env(env_cfg.sim, demand_pool=env_cfg.demand_pool, seed=seed)
    return configure(env, env_cfg, training=True)


class WorkerCollector(Collector):
    """torchrl's single-env ``Collector`` whose ``set_seed`` takes the iteration's index.

    ``set_seed(i)`` picks this worker's demand and action-sampling seeds for iteration
    ``i``; both are applied when the next rollout starts, as the same seeds would be on a
    ParallelEnv's worker. The ParallelEnv path's episodes are the schedule's second after
    ``set_seed`` (:class:`~dvs_rg.training.collection.Collection`), so one seed is skipped
    here too. (torchrl's worker loop also reseeds torch right after ``set_seed``: one more
    reason to wait.)
    """

    def __init__(self, *args, seeds: IterationSeeds, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.seeds = seeds
        self._iteration: int | None = None

    def set_seed(self, seed: int, static_seed: bool = False) -> int:
        self._iteration = seed
        return seed  # every worker gets the iteration's index

    def rollout(self):
        if self._iteration is not None:
            i, worker = self._iteration, self.worker_idx or 0
            self.env.set_seed(self.seeds.worker_demand(i, worker), static_seed=True)
            self.env.base_env.skip_episode()  # the episode the ParallelEnv path skips
            torch.manual_seed(self.seeds.worker_sampling(i, worker))
            self._iteration = None
        return super().rollout()


class WorkerCollectors:
    """``num_workers`` workers that each collect ``frames_per_worker`` frames an
    iteration with their own copy of ``policy``; batches are stacked ``[workers, time]``
    like a ParallelEnv's. Call :meth:`sync_weights` after each update."""

    def __init__(
        self,
        kind: str,
        env_cfg: EnvConfig,
        policy: torch.nn.Module,
        frames_per_worker: int,
        seeds: IterationSeeds,
        ray_address: str | None = None,
    ) -> None:
        self.policy = policy
        #: DVS-Rule, MTFC and no control hold no weights: there is nothing to send.
        self.learns = isinstance(policy, torch.nn.Module) and any(True for _ in policy.parameters())
        n = env_cfg.num_workers
        # local processes take on this one's environment variables (not so a Ray node's)
        call = worker_call if kind == "processes" else partial
        factories = [call(worker_env, env_cfg, seeds.seed + w) for w in range(n)]
        if kind == "processes":
            # torchrl's collector takes the global start method, and sets ``spawn`` if none is set
            if multiprocessing.get_start_method(allow_none=True) is None:
                worker_context()  # the forkserver's preload
                multiprocessing.set_start_method(start_method())
            self.collector = MultiSyncCollector(
                factories, policy, frames_per_batch=frames_per_worker * n, cat_results="stack",
                collector_class=partial(WorkerCollector, seeds=seeds), total_frames=-1, reset_at_each_iter=True,
            )  # fmt: skip
        elif kind == "ray":
            from dvs_rg.core.distributed import init_ray

            init_ray(ray_address)  # a clear error without the [ray] extra
            from torchrl.collectors.distributed import RayCollector

            self.collector = RayCollector(
                factories, policy, frames_per_batch=frames_per_worker * n, sync=True,
                collector_class=WorkerCollector, num_collectors=n,
                collector_kwargs=[{"seeds": seeds, "worker_idx": w} for w in range(n)],
                remote_configs={"num_cpus": 1, "num_gpus": 0}, reset_at_each_iter=True,
                total_frames=2**62,  # RayCollector reads -1 as "no frames", not as "no limit"
            )  # fmt: skip
        else:
            raise ValueError(f"env.collector={kind!r}: WorkerCollectors runs 'processes' or 'ray'")
        if kind == "ray":
            # the actors were built from this policy: sending its weights before the first batch
            # changes nothing, and tells RayCollector the sync is set up (else a UserWarning)
            self.collector.update_policy_weights_(self.policy)
        self._batches = iter(self.collector)

    def collect(self, iteration: int):
        """Iteration ``iteration``'s batch ``[workers, frames_per_worker]``."""
        self.collector.set_seed(iteration)
        return next(self._batches)

    def sync_weights(self) -> None:
        """Send the parent policy's weights to every worker (none for a controller)."""
        if self.learns:
            self.collector.update_policy_weights_(self.policy)

    def shutdown(self) -> None:
        self.collector.shutdown()
