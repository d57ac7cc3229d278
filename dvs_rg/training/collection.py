"""One iteration's batch from a run's workers, whichever kind, with the recovery written once.

``env.collector=parallel`` steps a ParallelEnv of SUMO workers from here (one torchrl
``Collector`` for the run); ``processes`` and ``ray`` hand the iteration to workers that
run their own policy copy (:class:`~dvs_rg.training.collectors.WorkerCollectors`). Either way a
crashed or hung worker restarts the workers and repeats the iteration, which comes out the
same (its seeds depend only on the run's seed, the iteration and the worker's index), until
``env.max_worker_restarts`` restarts are used up: then :class:`WorkerFailure`.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable

import torch
from torchrl.collectors import Collector
from tqdm import tqdm

from dvs_rg.algorithms.base_controller import configure
from dvs_rg.config.schemas import TrainConfig
from dvs_rg.core.errors import WorkerFailure
from dvs_rg.envs.merge_env import make_parallel_env
from dvs_rg.envs.parallel import failed_workers
from dvs_rg.training.collectors import WorkerCollectors, worker_env
from dvs_rg.training.seeding import IterationSeeds


def spec_env(cfg: TrainConfig):
    """The run's environment: the ParallelEnv that collects (``parallel``), or one worker's
    environment for the specs only (``processes``/``ray``: SUMO starts on a reset)."""
    if cfg.env.collector != "parallel":
        return worker_env(cfg.env, cfg.seed)
    c = cfg.env
    env = make_parallel_env(c.sim, c.num_workers, demand_pool=c.demand_pool, seed=cfg.seed, pipe_timeout=c.pipe_timeout)
    return configure(env, c, training=True)


class Collection:
    """The run's batches: :meth:`collect` gives iteration ``i``'s, restarting failed workers.

    ``on_restart(restarts, i)`` is told of each restart (the run logs it); ``explain(failure,
    i)`` words the error once the restarts are used up (where the run can resume from)."""

    def __init__(
        self,
        cfg: TrainConfig,
        env,
        policy,
        seeds: IterationSeeds,
        on_restart: Callable[[int, int], None],
        explain: Callable[[str, int, int], str],
    ) -> None:
        self.cfg = cfg
        self.env = env
        self.policy = policy
        self.seeds = seeds
        self.on_restart = on_restart
        self.explain = explain
        self.restarts = 0
        self.workers: WorkerCollectors | None = None
        self.collector: _RunCollector | None = None
        if cfg.env.collector != "parallel":
            self.workers = self._make_workers()

    @property
    def frames_per_iteration(self) -> int:
        c = self.cfg
        return c.env.sim.steps_per_episode * c.algo.episodes_per_iteration * c.env.num_workers

    @property
    def per_step_sync(self) -> bool:
        """A ParallelEnv stepped from here waits for every worker at every step."""
        return self.workers is None

    def collect(self, i: int):
        """``(sampling seed, batch)`` of iteration ``i``."""
        seed = self.seeds.sampling(i)
        while True:
            torch.manual_seed(seed)
            try:
                return seed, self._once(i)
            except Exception as exc:
                failure = self._failure(exc)
                if failure is None:
                    raise
                self._restart(*failure, i, exc)

    def sync_weights(self) -> None:
        """After an update: the workers' policy copies take the new weights."""
        if self.workers is not None:
            self.workers.sync_weights()

    def close(self) -> None:
        try:
            if self.workers is not None:
                self.workers.shutdown()
                self.workers = None
            self._drop_collector()
        finally:
            self.env.close(raise_if_closed=False)

    # -- one attempt, and what a failure was --
    def _once(self, i: int):
        if self.workers is not None:
            return self.workers.collect(i)
        # demand repeats every demand_pool iterations: a bounded number of warm-ups
        # paired_demand: every worker gets the same seed (torchrl's static_seed)
        self.env.set_seed(self.seeds.demand(i), static_seed=self.cfg.env.paired_demand)
        if self.collector is not None and self.collector.reusable:
            self.collector.as_if_built()
        else:
            self._drop_collector()
            self.collector = _RunCollector(
                self.env, self.policy, self.frames_per_iteration, self.cfg.algo.episodes_per_iteration
            )
        try:
            return self.collector.collect()
        except BaseException:
            with contextlib.suppress(Exception):  # the rollout's own error is the one to raise
                self._drop_collector()  # an interrupted rollout leaves the collector mid-episode
            raise

    def _drop_collector(self) -> None:
        if self.collector is not None:
            collector, self.collector = self.collector, None
            collector.shutdown()

    def _failure(self, exc: BaseException) -> tuple[str, str] | None:
        """What failed and a detail, worded for the log; None when ``exc`` is not a worker's failure."""
        if self.workers is not None:  # a dead process, a lost Ray actor or node
            cause = str(exc).splitlines()[0] if str(exc) else ""
            return f"a {self.cfg.env.collector} worker failed", f" ({type(exc).__name__}: {cause})"
        if not isinstance(exc, RuntimeError | BrokenPipeError | EOFError | ConnectionError):
            return None
        named = failed_workers(exc)
        workers = self.env.base_env.worker_processes()
        if named is None:
            dead = [i for i, w in enumerate(workers) if not w.is_alive()]
            if not dead:
                return None
            named = (dead, "dead")
        indices, kind = named
        pids = [str(workers[i].pid) for i in indices if i < len(workers)]
        pid = f" (pid {', '.join(pids)})" if pids else ""
        what = "died" if kind == "dead" else f"hung (no answer in {self.cfg.env.pipe_timeout:g} s)"
        return f"SUMO worker {', '.join(map(str, indices))}{pid} {what}", ""

    def _restart(self, failure: str, detail: str, i: int, exc: BaseException) -> None:
        """Count one restart for ``failure`` in iteration ``i`` and rebuild the workers, or
        raise :class:`WorkerFailure` when ``env.max_worker_restarts`` are used up."""
        limit = self.cfg.env.max_worker_restarts
        if self.restarts >= limit:
            if self.workers is None:
                self.env.base_env.kill_workers()  # a hung worker would stall the close
            raise WorkerFailure(self.explain(failure, i, self.restarts)) from exc
        self.restarts += 1
        tqdm.write(
            f"[dvs_rg] {failure} during iteration {i + 1}{detail}; restarting the workers "
            f"({self.restarts}/{limit}) and repeating the iteration"
        )
        self.on_restart(self.restarts, i)
        if self.workers is not None:
            with contextlib.suppress(Exception):  # the workers are being replaced anyway
                self.workers.shutdown()
            self.workers = self._make_workers()
        else:
            try:
                with contextlib.suppress(Exception):  # its env is being replaced anyway
                    self._drop_collector()
                self.env.base_env.kill_workers()
            finally:
                self.env.close(raise_if_closed=False)
            self.env = spec_env(self.cfg)

    def _make_workers(self) -> WorkerCollectors:
        c = self.cfg
        per_worker = c.env.sim.steps_per_episode * c.algo.episodes_per_iteration
        return WorkerCollectors(c.env.collector, c.env, self.policy, per_worker, self.seeds, c.env.ray_address)


class _RunCollector:
    """The ``parallel`` path's one torchrl ``Collector``, built on a run's first iteration
    (or after a restart) and kept, whose batches are those of a collector built anew for
    every iteration, as the run's records were made with.

    A fresh ``Collector`` resets the env and calls the policy on that observation while it
    is built, before the rollout's own reset. So each later iteration, after ``set_seed``,
    skips the schedule's first episode in every worker (:meth:`MergeEnv.skip_episode`: no
    SUMO start, about 0.2 s an iteration) and calls the policy as often as the construction
    did, on the first construction's observation: the sampling stream is then where a fresh
    collector would leave it. The observation's values do not matter: the policies that keep
    state (exploration noise, MTFC, the switch) start over at the rollout's first step, whose
    time is 0 again. And the reset that torchrl makes after each worker's last episode of an
    iteration, which nobody steps, is a placeholder (:meth:`MergeEnv.placeholder_resets_after`):
    no SUMO start either."""

    def __init__(self, env, policy, frames: int, episodes: int) -> None:
        self.env, self.policy = env, policy
        # the construction's reset is the schedule's episode 0, then the rollout's 1..episodes
        env.base_env.placeholder_resets_after(episodes)
        seen: list = []
        #: A policy that is not a torch module (no_vsl's constant limits) cannot be counted:
        #: its collector is built anew each iteration, as before.
        self.reusable = isinstance(policy, torch.nn.Module)
        hook = policy.register_forward_pre_hook(lambda _, args: seen.append(args[0].copy())) if self.reusable else None
        try:
            self.collector = Collector(
                env, policy, frames_per_batch=frames, total_frames=-1,
                reset_at_each_iter=True, auto_register_policy_transforms=False,
            )  # fmt: skip
        finally:
            if hook is not None:
                hook.remove()
        self.policy_calls = len(seen)
        self.observation = seen[0] if seen else None
        self.batches = iter(self.collector)

    def as_if_built(self) -> None:
        """What building a new collector would have done to the workers' schedules and to
        the sampling stream, without its reset."""
        self.env.base_env.skip_episode()
        with torch.no_grad():
            for _ in range(self.policy_calls):
                self.policy(self.observation.copy())

    def collect(self):
        return next(self.batches)

    def shutdown(self) -> None:
        self.collector.shutdown(close_env=False)
