"""Rollout workers with their own policy copy (``env.collector=processes``): the demand a
ParallelEnv's workers get, their own sampling seeds, weights that follow the learner.
(Training on 3 of them, with a worker killed: ``test_recovery``; on Ray: ``test_ray``.)"""

from __future__ import annotations

import dataclasses

import pytest
import torch
from tensordict.nn import TensorDictModule
from torchrl.collectors import Collector

from dvs_rg.config.schemas import EnvConfig
from dvs_rg.core.errors import ConfigError
from dvs_rg.envs.merge_env import make_parallel_env
from dvs_rg.training.collectors import WorkerCollectors, worker_env
from dvs_rg.training.seeding import IterationSeeds
from tests.conftest import SHORT

ENV = EnvConfig(sim=SHORT, demand_pool=2)


class MeanLimit(torch.nn.Module):
    """One weight: every lane's limit is ``limit`` (m/s) plus standard normal noise."""

    def __init__(self, lanes: int) -> None:
        super().__init__()
        self.limit = torch.nn.Parameter(torch.tensor(20.0))
        self.lanes = lanes

    def forward(self, occupancy: torch.Tensor) -> torch.Tensor:
        return (self.limit + torch.randn(*occupancy.shape[:-1], self.lanes)).detach()


def _policy() -> TensorDictModule:
    lanes = worker_env(ENV, 0).action_spec.shape[-1]
    return TensorDictModule(MeanLimit(lanes), in_keys=["lane_occupancy"], out_keys=["action"])


def test_worker_processes_run_a_parallel_envs_demand_with_their_own_noise():
    seeds = IterationSeeds(seed=3, demand_pool=ENV.demand_pool)
    steps = ENV.sim.steps_per_episode
    parallel = make_parallel_env(ENV.sim, 2, demand_pool=ENV.demand_pool, seed=3)
    policy = _policy()
    try:
        parallel_demand = []
        for i in range(2):
            parallel.set_seed(seeds.demand(i))
            collector = Collector(parallel, None, frames_per_batch=2 * steps, total_frames=-1,
                                  reset_at_each_iter=True, auto_register_policy_transforms=False)  # fmt: skip
            parallel_demand.append(next(iter(collector))["demand_seed"][:, 0, 0].tolist())
            collector.shutdown(close_env=False)
    finally:
        parallel.close()
    workers = WorkerCollectors("processes", ENV, policy, steps, seeds)
    try:
        first = workers.collect(0)
        with torch.no_grad():
            policy.module.limit.fill_(25.0)
        workers.sync_weights()
        second = workers.collect(1)
    finally:
        workers.shutdown()
    assert first.shape == second.shape == torch.Size([2, steps])
    assert [
        first["demand_seed"][:, 0, 0].tolist(),
        second["demand_seed"][:, 0, 0].tolist(),
    ] == parallel_demand
    # each worker samples its own noise; the new weight reached both
    assert not torch.equal(first["action"][0], first["action"][1])
    assert abs(float(first["action"].mean()) - 20.0) < 1.0
    assert abs(float(second["action"].mean()) - 25.0) < 1.0


def test_an_unknown_collector_is_named():
    with pytest.raises(
        ConfigError,
        match=r"env.collector='threads' is not allowed: one of \('parallel', 'processes', 'ray'\)",
    ):
        dataclasses.replace(ENV, collector="threads")


@pytest.mark.parametrize("name", ["no_vsl", "rule", "mtfc"])
def test_every_controller_can_be_sent_to_a_worker_process(name):
    """Worker processes and Ray actors receive the policy pickled: the controllers that do
    not learn pickle too, and act the same after the trip."""
    import pickle

    from dvs_rg.algorithms.registry import make_controller
    from dvs_rg.sim.session import SumoSession

    env = worker_env(ENV, 0)  # specs only: SUMO starts on a reset
    controller = make_controller(name, env, SumoSession(ENV.sim).layout)
    copy = pickle.loads(pickle.dumps(controller))
    td = env.full_observation_spec.zero()
    assert torch.equal(copy(td.clone())["action"], controller(td.clone())["action"])


def test_the_runs_one_parallel_collector_gives_the_batches_of_one_built_each_iteration():
    """``parallel`` keeps one torchrl Collector for the run; its batches must be those of a
    collector built anew each iteration (how every committed run was collected): the same
    demand in each worker and the same sampling stream, with weights that change between
    iterations. Without :meth:`_RunCollector.as_if_built` the demand seeds and the noise move."""
    from dvs_rg.config.schemas import TrainConfig
    from dvs_rg.training.collection import Collection, spec_env

    cfg = TrainConfig(env=ENV, seed=3, out_dir="unused")
    seeds = IterationSeeds(seed=3, demand_pool=ENV.demand_pool)
    policy = _policy()
    frames = ENV.sim.steps_per_episode * ENV.num_workers
    want = []
    env = make_parallel_env(ENV.sim, ENV.num_workers, demand_pool=ENV.demand_pool, seed=3)
    try:
        for i in range(3):
            with torch.no_grad():
                policy.module.limit.fill_(20.0 + i)
            torch.manual_seed(seeds.sampling(i))
            env.set_seed(seeds.demand(i), static_seed=ENV.paired_demand)
            collector = Collector(env, policy, frames_per_batch=frames, total_frames=-1,
                                  reset_at_each_iter=True, auto_register_policy_transforms=False)  # fmt: skip
            want.append(next(iter(collector)))
            collector.shutdown(close_env=False)
    finally:
        env.close()
    collection = Collection(cfg, spec_env(cfg), policy, seeds, lambda *_: None, lambda *_: "")
    got = []
    try:
        for i in range(3):
            with torch.no_grad():
                policy.module.limit.fill_(20.0 + i)
            got.append(collection.collect(i)[1])
        calls = collection.collector.policy_calls
    finally:
        collection.close()
    assert calls >= 1  # the construction's policy calls are what the later iterations repeat
    for i, (w, g) in enumerate(zip(want, got, strict=True)):
        assert g["demand_seed"].tolist() == w["demand_seed"].tolist(), i
        assert torch.equal(g["action"], w["action"]), i
        assert torch.equal(g["next", "reward"], w["next", "reward"]), i
        assert torch.equal(g["next", "lane_occupancy"], w["next", "lane_occupancy"]), i  # the last step's too
    assert want[0]["demand_seed"].tolist() != want[1]["demand_seed"].tolist()  # a new demand each iteration


def test_a_reset_after_the_iterations_episodes_is_a_placeholder_that_starts_no_sumo():
    """The collector resets each env after an iteration's last episode; nobody steps that
    episode, so it returns the spec's zeros without a SUMO start (and the next ``set_seed``
    runs real episodes again)."""
    env = worker_env(ENV, 0)
    try:
        env.base_env.placeholder_resets_after(1)
        env.set_seed(5)
        first = env.reset()  # the schedule's episode 0 (a collector's construction)
        second = env.reset()  # episode 1, the iteration's
        episode = env.base_env.session.metrics  # a SUMO start begins a new episode's metrics
        third = env.reset()
        assert float(second["lane_occupancy"].sum()) > 0 and float(first["v_ma"]) >= 0
        assert float(third["lane_occupancy"].abs().sum()) == 0 and int(third["demand_seed"]) == 0
        assert env.base_env.session.metrics is episode  # SUMO did not start
        env.set_seed(5)
        again = env.reset()
        assert torch.equal(again["lane_occupancy"], first["lane_occupancy"])  # real again
    finally:
        env.close()
