"""The congested preset's learning signal: the KL early stop, advantages per demand seed,
paired demand across workers, the system-time reward and best.pt picked by tts_system."""

from __future__ import annotations

from types import SimpleNamespace

import pytest
import torch
from hydra import compose, initialize_config_dir
from tensordict import TensorDict

from benchmarks.ppo_trust_region import measure_update
from dvs_rg.algorithms.ppo import normalize_per_seed
from dvs_rg.config.schemas import LoggerConfig, PPOConfig, RewardConfig, register_configs, to_dataclass
from dvs_rg.core.errors import ConfigError
from dvs_rg.envs.merge_env import make_parallel_env
from dvs_rg.envs.transforms import SystemTimeReward
from dvs_rg.sim.config import SimConfig
from dvs_rg.training.run import Run
from tests.test_train import ROOT


def test_the_kl_early_stop_ends_the_epochs_inside_the_trust_region():
    """The synthetic batch of benchmarks/ppo_trust_region: without the stop, 240 steps end at
    KL ≈ 7 × target; with it, a few steps end near the target."""
    free = measure_update(3e-4, kl_stop=None)
    stopped = measure_update(3e-4, kl_stop=1.5)
    assert free["gradient_steps"] == 240 and free["kl"] > 0.04
    assert 1 <= stopped["gradient_steps"] < 20
    assert stopped["kl"] < 0.03 and stopped["clip_fraction"] < free["clip_fraction"]


def test_advantages_are_standardised_within_each_demand_seed():
    generator = torch.Generator().manual_seed(0)
    # two workers on two demands: the second seed's advantages are shifted and wider
    advantage = torch.randn(2, 40, 1, generator=generator)
    advantage[1] = 5.0 + 3.0 * advantage[1]
    seeds = torch.tensor([[7], [9]]).expand(2, 40).unsqueeze(-1)
    out = normalize_per_seed(advantage, seeds)
    for row in out:
        assert float(row.mean()) == pytest.approx(0.0, abs=1e-5)
        assert float(row.std()) == pytest.approx(1.0, abs=1e-4)
    # one seed for both workers (paired demand): standardised together, order kept
    together = normalize_per_seed(advantage, torch.full_like(seeds, 7))
    assert float(together.mean()) == pytest.approx(0.0, abs=1e-5)
    assert torch.equal(together.argsort(dim=1), advantage.argsort(dim=1))


def test_the_system_reward_is_minus_the_vehicles_in_the_system_over_ref():
    reward = SystemTimeReward(control_interval=30, ref=200)
    before = TensorDict({"metrics": {"tts_system": torch.tensor([1.0])}}, [])
    # 200 vehicles for 30 s add 200 * 30 / 3600 veh·h
    after = TensorDict({"metrics": {"tts_system": torch.tensor([1.0 + 200 * 30 / 3600])},
                        "reward": torch.tensor([0.5])}, [])  # fmt: skip
    assert reward._step(before, after)["reward"].item() == pytest.approx(-1.0)
    with pytest.raises(ConfigError, match="system_ref"):
        RewardConfig(form="system", system_ref=0)
    with pytest.raises(ConfigError, match="env.reward.form"):
        RewardConfig(form="tts")


def test_bad_learning_signal_options_are_named():
    with pytest.raises(ConfigError, match="algo.advantage_norm.*worker"):
        PPOConfig(advantage_norm="worker")
    with pytest.raises(ConfigError, match="algo.kl_stop=0"):
        PPOConfig(kl_stop=0)
    with pytest.raises(ConfigError, match="logger.select.*tts_system"):
        LoggerConfig(select="npc")


def test_paired_demand_gives_every_worker_the_same_demand_seed():
    sim = SimConfig(scenario="lanedrop", window_begin=3000, window_end=3060)
    env = make_parallel_env(sim, 2, seed=3)
    try:
        seeds = {}
        for paired in (False, True):
            env.set_seed(123, static_seed=paired)
            td = env.rollout(1, break_when_any_done=False)
            seeds[paired] = td["demand_seed"][:, 0, 0].tolist()
    finally:
        env.close()
    assert seeds[False][0] != seeds[False][1]
    assert seeds[True][0] == seeds[True][1] == seeds[False][0]


def test_best_pt_can_be_picked_by_the_lowest_validation_tts_system():
    history = [
        {"eval": {"return": 50.0, "tts_system": 120.0}},
        {"eval": {"return": 52.0, "tts_system": 125.0}},
    ]
    for select, best in (("return", 52.0), ("tts_system", -120.0)):
        run = SimpleNamespace(cfg=SimpleNamespace(logger=LoggerConfig(select=select)), history=history)
        run._score = Run._score.__get__(run)
        assert Run._best_score(run) == best


def test_the_congested_experiments_compose_with_their_stated_settings():
    register_configs()
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        for exp, state in (("rg_congested", "graph"), ("ppo_congested", "flat"), ("td3_congested", None)):
            cfg = to_dataclass(compose("config", [f"+experiment={exp}", "out_dir=/tmp/x"]))
            assert (cfg.env.sim.scenario, cfg.env.sim.driver) == ("lanedrop", "eidm")
            assert cfg.env.paired_demand and cfg.env.reward.form == "system"
            assert cfg.logger.select == "tts_system"
            if exp in ("rg_congested", "ppo_congested"):  # issue 20: exploration and advantages a batch can credit
                assert cfg.model.state == state and cfg.algo.advantage == "paired"
                assert cfg.algo.exploration == "episode" and cfg.algo.antithetic
                assert cfg.model.state_independent_scale and cfg.model.critic_time
            elif state is not None:
                assert cfg.model.state == state and cfg.algo.advantage_norm == "seed"
            else:
                assert cfg.algo.name == "td3"
        paper = to_dataclass(compose("config", ["+experiment=rg", "out_dir=/tmp/x"]))
        assert paper.env.reward.form == "paper" and not paper.env.paired_demand
        assert paper.algo.advantage_norm == "batch" and paper.logger.select == "return"
