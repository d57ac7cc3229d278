"""The TorchRL and Gymnasium environments on short windows; the 2-worker ParallelEnv."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from torchrl.envs.utils import check_env_specs

import dvs_rg
from dvs_rg.core.errors import ConfigError
from dvs_rg.envs.features import lane_node_features
from dvs_rg.envs.merge_env import make_env, make_parallel_env
from tests.conftest import SHORT


@pytest.fixture(scope="module")
def env():
    e = make_env(SHORT, seed=21)
    yield e
    e.close()


def test_specs_pass_torchrls_check(env):
    check_env_specs(env, seed=21)


def test_rollout_shapes_features_and_final_metrics(env):
    td = env.rollout(100, break_when_any_done=True)
    assert td.batch_size == torch.Size([SHORT.steps_per_episode])
    nodes = td["lane_nodes"]
    assert nodes.shape == (4, 22, 2)
    assert td["observation"].shape == (4, 44)
    torch.testing.assert_close(td["observation"][0].view(22, 2), nodes[0])
    expected = lane_node_features(td["lane_occupancy"], td["lane_speed"], 33.33)
    torch.testing.assert_close(nodes, expected)
    assert td["adjacency"].shape == (4, 22, 22) and td["adjacency"][0].sum() == 50
    assert td["next", "done"][-1].item() and not td["next", "done"][:-1].any()
    assert td["next", "truncated"][-1].item() and not td["next", "terminated"].any()
    final = td["next", "metrics"][-1]
    assert final["bt"].item() > 0 and final["delay"].item() > 0 and final["npc"].item() >= 0
    assert ((td["next", "reward"] >= 0) & (td["next", "reward"] <= 1)).all()
    assert td["next", "time"][-1].item() == 3120


def test_out_of_range_actions_are_clipped_and_counted(env):
    td = env.reset()
    td["action"] = torch.tensor([100.0, 0.0, 20.0, 20.0, 20.0])
    out = env.step(td)
    assert out["next", "metrics", "clipped_actions"].item() == 2
    lib = env.base_env.session._lib
    posted = [lib.lane.getMaxSpeed(lane) for lane in env.base_env.layout.controlled_lanes]
    assert posted == pytest.approx([30.76, 12.88, 20.0, 20.0, 20.0])


def test_non_finite_action_is_an_error_naming_it(env):
    td = env.reset()
    td["action"] = torch.tensor([float("nan"), 20.0, 20.0, 20.0, 20.0])
    with pytest.raises(ValueError, match=r"action=\[nan.*must be finite"):
        env.step(td)


def test_same_seed_same_episode_through_the_env():
    def run():
        e = make_env(SHORT, seed=5)
        torch.manual_seed(0)
        td = e.rollout(100)
        e.close()
        return td["next", "metrics"][-1].to_dict(), td["next", "reward"]

    (m1, r1), (m2, r2) = run(), run()
    assert m1 == m2
    torch.testing.assert_close(r1, r2)


def test_parallel_env_runs_two_workers_with_distinct_reproducible_demand():
    def run():
        e = make_parallel_env(SHORT, num_workers=2, seed=8)
        try:
            check_env_specs(e, seed=8)
            torch.manual_seed(0)
            return e.rollout(100)
        finally:
            e.close()

    td = run()
    assert td.batch_size == torch.Size([2, 4])
    assert td["lane_nodes"].shape == (2, 4, 22, 2)
    tst = td["next", "metrics", "tst"][:, -1]
    occupancy = td["lane_occupancy"][:, 0]
    assert not torch.equal(occupancy[0], occupancy[1])  # distinct demand per worker
    again = run()
    torch.testing.assert_close(again["next", "metrics", "tst"][:, -1], tst)
    torch.testing.assert_close(again["next", "reward"], td["next", "reward"])


def test_gymnasium_registration_and_final_info():
    assert dvs_rg.ENV_ID in gym.registry
    env = gym.make(dvs_rg.ENV_ID, window_end=3090)
    try:
        obs, info = env.reset(seed=3)
        assert env.observation_space.shape == (44,) and env.action_space.shape == (5,)
        assert obs.shape == (44,) and env.observation_space.contains(obs)
        terminated = truncated = False
        steps = 0
        while not (terminated or truncated):
            obs, reward, terminated, truncated, info = env.step(np.full(5, 25.0, dtype=np.float32))
            steps += 1
        assert steps == 3 and truncated and not terminated
        assert {"tst", "awt", "bt", "npc", "delay"} <= set(info)
        assert 0.0 <= reward <= 1.0
    finally:
        env.close()


def test_shared_limit_posts_one_limit_on_every_lane():
    from torchrl.envs import TransformedEnv

    from dvs_rg.envs.transforms import SharedLimit

    env = make_env(SHORT, seed=4)
    env = TransformedEnv(env.base_env, env.transform.clone())
    env.append_transform(SharedLimit(5))
    try:
        assert env.action_spec.shape == (1,)
        check_env_specs(env, seed=4)
        td = env.reset()
        td["action"] = torch.tensor([17.5])
        env.step(td)
        lib = env.base_env.session._lib
        assert [lib.lane.getMaxSpeed(lane) for lane in env.base_env.layout.controlled_lanes] == [17.5] * 5
    finally:
        env.close()


def test_a_killed_worker_is_reported_within_seconds():
    import os
    import signal
    import time

    env = make_parallel_env(SHORT, num_workers=2, seed=8)
    try:
        td = env.reset()
        assert env.base_env.BATCHED_PIPE_TIMEOUT == 120.0
        os.kill(env.base_env._workers[1].pid, signal.SIGKILL)
        td["action"] = torch.full((2, 5), 25.0)
        start = time.monotonic()
        with pytest.raises(RuntimeError, match="worker 1"):
            env.step(td)
        assert time.monotonic() - start < 5.0
    finally:
        env.close(raise_if_closed=False)


def test_a_hung_worker_is_reported_after_the_pipe_timeout():
    import os
    import signal
    import time

    env = make_parallel_env(SHORT, num_workers=2, seed=8)
    pid = None
    try:
        td = env.reset()
        env.base_env.BATCHED_PIPE_TIMEOUT = 2.0  # the default is SumoParallelEnv.pipe_timeout (120 s)
        pid = env.base_env._workers[0].pid
        os.kill(pid, signal.SIGSTOP)  # the worker hangs: alive, silent
        td["action"] = torch.full((2, 5), 25.0)
        start = time.monotonic()
        with pytest.raises(RuntimeError, match="within the 2.0 sec time limit"):
            env.step(td)
        assert 2.0 <= time.monotonic() - start < 6.0
    finally:
        if pid is not None:
            os.kill(pid, signal.SIGKILL)
        env.close(raise_if_closed=False)


@pytest.mark.parametrize("form", ["system", "hybrid"])
def test_gymnasium_rewards_on_a_preset_match_the_torchrl_run(form):
    """``preset`` and ``reward=``: the reward SB3 would train on is the TorchRL env's
    (SystemTimeReward, HybridReward: both from dvs_rg.envs.rewards) on the same scenario,
    demand and limits; the system reward sums to −TTS_system."""
    from dvs_rg.config.presets import scenario_preset
    from dvs_rg.config.schemas import EnvConfig, RewardConfig
    from dvs_rg.envs.setup import configure

    sim = scenario_preset("lanedrop_eidm", ["window_end=3120"])[1]
    env = gym.make(dvs_rg.ENV_ID, demand_seeds=[5], preset="lanedrop_eidm", reward=form, window_end=3120)
    limits = np.array([30.0, 14.0, 14.0, 20.0], dtype=np.float32)
    try:
        assert env.unwrapped.config == sim and env.action_space.shape == (4,)
        env.reset()
        rewards, paper, done = [], [], False
        while not done:
            _, reward, _, done, info = env.step(limits)
            rewards.append(reward)
            paper.append(info["paper_reward"])
    finally:
        env.close()
    ref = 200.0
    if form == "system":
        assert sum(rewards) == pytest.approx(-info["tts_system"] * 3600 / (sim.control_interval * ref), rel=1e-5)
    assert rewards != paper  # the training reward replaced the paper's, which info keeps
    tr = configure(make_env(sim, demand_seeds=[5]), EnvConfig(sim=sim, reward=RewardConfig(form=form)),
                   training=True)  # fmt: skip
    try:
        td = tr.reset()
        got = []
        for _ in rewards:
            td["action"] = torch.as_tensor(limits)
            td = tr.step(td)
            got.append(float(td["next", "reward"]))
            td = td["next"]
    finally:
        tr.close()
    assert got == pytest.approx(rewards, rel=1e-5, abs=1e-6)
    with pytest.raises(ConfigError, match="reward"):
        gym.make(dvs_rg.ENV_ID, reward="tts")
