"""The seeds of a training iteration: only the run's seed and the iteration's index enter.

Stream 0 drives action sampling and minibatches, stream 1 the workers' demand. A resumed
run therefore repeats an uninterrupted one, and a worker's episodes are the same wherever
the worker runs (a ParallelEnv process, a collector process or a Ray actor).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from torchrl._utils import seed_generator


def iteration_seed(seed: int, iteration: int, stream: int, *more: int) -> int:
    """A seed for iteration ``iteration`` of a run seeded ``seed``, on ``stream`` (and
    ``more``, e.g. a worker's index)."""
    return int(np.random.SeedSequence([seed, iteration, stream, *more]).generate_state(1)[0]) % (2**31)


@dataclass(frozen=True)
class IterationSeeds:
    """Where each worker's demand and action sampling come from in iteration ``i``.

    The demand repeats every ``demand_pool`` iterations (a bounded number of warm-ups).
    Worker ``w``'s demand seed is the iteration's seed passed ``w`` times through torchrl's
    seed chain, as ``ParallelEnv.set_seed`` hands it out, or the same for every worker
    with ``paired`` (torchrl's ``static_seed``).
    """

    seed: int
    demand_pool: int
    paired: bool = False

    def sampling(self, iteration: int) -> int:
        """The parent's seed for sampling and minibatches."""
        return iteration_seed(self.seed, iteration, 0)

    def demand(self, iteration: int) -> int:
        """The seed ``ParallelEnv.set_seed`` receives (worker 0's demand seed)."""
        return iteration_seed(self.seed, iteration % self.demand_pool, 1)

    def worker_demand(self, iteration: int, worker: int) -> int:
        """Worker ``worker``'s demand seed, as a ParallelEnv's worker gets it."""
        seed = self.demand(iteration)
        if not self.paired:
            for _ in range(worker):
                seed = seed_generator(seed)
        return seed

    def worker_sampling(self, iteration: int, worker: int) -> int:
        """The seed of a collector worker's own action sampling."""
        return iteration_seed(self.seed, iteration, 2, worker)
