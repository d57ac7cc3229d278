"""A learner's limits as a residual around a base controller (``env.base``, issue 35): the
untrained policy posts the controller's limits to the bit, on a real SUMO episode; a planted
offset far from the base is learnt on both of its branches; bad settings are refused by name."""

from __future__ import annotations

from dataclasses import replace

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import Bounded
from torchrl.envs.utils import ExplorationType, set_exploration_type

from dvs_rg.algorithms.offpolicy import build_actor_qvalue
from dvs_rg.algorithms.ppo import PPO, _init_mean, build_actor_critic
from dvs_rg.algorithms.registry import make_controller
from dvs_rg.config.controller_settings import SwitchConfig
from dvs_rg.config.presets import scenario_preset
from dvs_rg.config.schemas import BaseConfig, EnvConfig, ModelConfig, PPOConfig
from dvs_rg.core.errors import ConfigError
from dvs_rg.envs.base_limits import BASE_KEY
from dvs_rg.envs.merge_env import lane_adjacency
from dvs_rg.models.heads import WithBase, mlp
from dvs_rg.models.policy import make_actor_critic
from dvs_rg.rollout.action_path import exact_actor
from dvs_rg.rollout.runner import episode_env
from dvs_rg.sim.layouts import scenario_layout

LOW, HIGH = 12.88, 30.76
SPEC = Bounded(LOW, HIGH, shape=(2,))
SWITCH = {"on": 0.08, "off": 0.056, "min_hold": 4, "plan": [30.76, 12.88, 12.88, 30.76]}


def _residual_ppo(config: PPOConfig, reads_base: bool = False) -> PPO:
    """A residual actor on a 3-feature observation; ``reads_base``: it also reads the base's
    limits (``model.actor_base``)."""
    torch.manual_seed(0)
    net = WithBase(mlp(3 + 2, 2, [16]), SPEC.space.low, SPEC.space.high) if reads_base else mlp(3, 2, [16])
    _init_mean(net, SPEC, None, scale_rows=False, squash="clip", residual=True)
    actor, critic = make_actor_critic(
        net, mlp(3, 1, [16]), "observation", SPEC, state_independent_scale=True,
        scale_mapping="biased_softplus_0.5", init_scale=0.5, squash="clip", base_key=BASE_KEY,
        actor_keys=(BASE_KEY,) if reads_base else (),
    )  # fmt: skip
    return PPO.build(actor, critic, config)


def _bases(sign: torch.Tensor) -> torch.Tensor:
    """The base's limits: (18, 24) where feature 0 is positive, (24, 18) where negative."""
    return torch.where(sign > 0, torch.tensor([18.0, 24.0]), torch.tensor([24.0, 18.0]))


def _offset_batch(ppo: PPO, n: int = 200) -> TensorDict:
    """One-step episodes whose best limits are the base + (4, -3) m/s on both branches."""
    sign = torch.where(torch.rand(n, 1, 1) < 0.5, -1.0, 1.0)
    obs = torch.cat([sign, 0.1 * torch.randn(n, 1, 2)], -1)
    base = _bases(sign)
    return _scored_batch(ppo, obs, base, base + torch.tensor([4.0, -3.0]))


def _scored_batch(ppo: PPO, obs: torch.Tensor, base: torch.Tensor, best: torch.Tensor) -> TensorDict:
    """The actor's one-step episodes on ``obs`` around ``base``, rewarded by their distance to ``best``."""
    n = obs.shape[0]
    td = TensorDict({"observation": obs, BASE_KEY: base, "demand_seed": torch.zeros(n, 1, 1, dtype=torch.int64)},
                    [n, 1])  # fmt: skip
    with torch.no_grad():
        td = ppo.actor(td)
    reward = -((td["action"] - best) ** 2).sum(-1, keepdim=True) / 100
    flag = torch.ones(n, 1, 1, dtype=torch.bool)
    td["next"] = TensorDict(
        {"observation": obs, BASE_KEY: base, "reward": reward, "done": flag, "terminated": flag,
         "truncated": ~flag}, [n, 1],
    )  # fmt: skip
    return td


def _probe(ppo: PPO) -> torch.Tensor:
    sign = torch.tensor([[1.0], [-1.0]])
    probe = TensorDict({"observation": torch.cat([sign, torch.zeros(2, 2)], -1), BASE_KEY: _bases(sign)}, [2])
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        return ppo.actor(probe)["action"]


def test_a_residual_starts_as_its_base_and_learns_a_planted_offset_on_both_branches():
    ppo = _residual_ppo(PPOConfig(lr=3e-3, anneal_lr=False, reward_loc=0.0, epochs=10))
    start = _probe(ppo)
    assert torch.equal(start, torch.tensor([[18.0, 24.0], [24.0, 18.0]]))  # the base, to the bit
    torch.manual_seed(1)
    for i in range(40):
        ppo.update(_offset_batch(ppo), torch.Generator().manual_seed(i))
    learnt = _probe(ppo)
    torch.testing.assert_close(learnt, torch.tensor([[22.0, 21.0], [28.0, 15.0]]), atol=1.0, rtol=0)


def _hidden_branch_batch(ppo: PPO, n: int = 200) -> TensorDict:
    """One-step episodes whose observation does not tell the base's branch (the switch's
    hysteresis band): the best limits are the base + (4, -3) m/s where the base is (18, 24)
    and the base + (-3, 4) where it is (24, 18)."""
    sign = torch.where(torch.rand(n, 1, 1) < 0.5, -1.0, 1.0)
    obs = 0.1 * torch.randn(n, 1, 3)
    base = _bases(sign)
    return _scored_batch(ppo, obs, base, base + torch.where(sign > 0, torch.tensor([4.0, -3.0]), torch.tensor([-3.0, 4.0])))


def _probe_hidden(ppo: PPO) -> torch.Tensor:
    sign = torch.tensor([[1.0], [-1.0]])
    probe = TensorDict({"observation": torch.zeros(2, 3), BASE_KEY: _bases(sign)}, [2])
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        return ppo.actor(probe)["action"]


@pytest.mark.parametrize("reads_base", [True, False])
def test_an_actor_that_reads_its_base_learns_a_branch_the_state_cannot_tell(reads_base):
    """``model.actor_base``: where the observation is the same on both of the base's branches,
    only an actor that reads the base learns both planted offsets; one that reads the state
    alone learns their mean and misses each by about 3.5 m/s per lane."""
    ppo = _residual_ppo(PPOConfig(lr=3e-3, anneal_lr=False, reward_loc=0.0, epochs=10), reads_base)
    assert torch.equal(_probe_hidden(ppo), torch.tensor([[18.0, 24.0], [24.0, 18.0]]))  # the base, to the bit
    torch.manual_seed(1)
    for i in range(40):
        ppo.update(_hidden_branch_batch(ppo), torch.Generator().manual_seed(i))
    learnt = _probe_hidden(ppo)
    best = torch.tensor([[22.0, 21.0], [21.0, 22.0]])
    if reads_base:
        torch.testing.assert_close(learnt, best, atol=1.0, rtol=0)
    else:
        assert float((learnt - best).abs().max()) > 2.5


@pytest.fixture(scope="module")
def switch_episode():
    """The switch's episode on the feedback preset (20 min, the peak 5 min in: it switches on
    at decision 14 of 40), run once for both of the test's parameters."""
    _, sim, _ = scenario_preset("lanedrop_eidm_peak_wide")
    sim = replace(sim, window_end=sim.window_begin + 1200, peak_onset=[300, 300])
    plain = episode_env(EnvConfig(sim=sim), [20001])
    try:
        switch = make_controller("switch", plain, scenario_layout(sim), SwitchConfig(**SWITCH))
        with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
            return sim, plain.rollout(sim.steps_per_episode, policy=switch)
    finally:
        plain.close()


@pytest.mark.parametrize("actor_base", [False, True])
def test_an_untrained_residual_posts_the_switch_on_a_real_episode(actor_base, switch_episode):
    """On the feedback preset, the zero residual's episode is the switch's (whether or not the
    actor reads the base): the same limits at every decision and the same tts_system."""
    sim, theirs = switch_episode
    env = episode_env(EnvConfig(sim=sim, base=BaseConfig("switch", dict(SWITCH))), [20001])
    try:
        model = ModelConfig(squash="clip", init_std=0.4, state_independent_scale=True, actor_base=actor_base)
        actor, _ = build_actor_critic(model, env, lane_adjacency(sim))
        with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
            ours = env.rollout(sim.steps_per_episode, policy=exact_actor(actor, env))
    finally:
        env.close()
    assert torch.equal(ours["action"], theirs["action"])
    assert torch.equal(ours[BASE_KEY], theirs["action"])
    lane1 = theirs["action"][:, 1]
    assert (lane1 == torch.tensor(HIGH)).any() and (lane1 == torch.tensor(LOW)).any()  # it switched on
    assert float(ours["next", "metrics", "tts_system"][-1]) == float(theirs["next", "metrics", "tts_system"][-1])


def test_a_policy_file_of_an_actor_that_reads_its_base_posts_the_same_when_loaded(tmp_path):
    """``model.actor_base`` travels in the policy file: evaluation rebuilds the actor that
    reads the base and posts what the trained one posts."""
    import dataclasses

    from dvs_rg.config.schemas import TrainConfig, algo_config
    from dvs_rg.evaluation.methods import load_policy_method
    from dvs_rg.training.policy import fingerprint, save_policy

    _, sim, _ = scenario_preset("lanedrop_eidm_peak_wide")
    sim = replace(sim, window_end=sim.window_begin + 600, peak_onset=[0, 0])
    env_cfg = EnvConfig(sim=sim, base=BaseConfig("switch", dict(SWITCH)))
    model = ModelConfig(squash="clip", state_independent_scale=True, actor_base=True)
    env = episode_env(env_cfg, [20001])
    try:
        actor, _ = build_actor_critic(model, env, lane_adjacency(sim))
        torch.manual_seed(3)
        with torch.no_grad():
            for p in actor.parameters():
                p.add_(0.1 * torch.randn_like(p))  # a residual that is not zero
        td = env.reset()
        with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
            td[BASE_KEY] = torch.tensor([30.76, 12.88, 12.88, 30.76])  # the switch on
            ours = actor(td.clone())["action"]
            cfg = TrainConfig(algo=algo_config("ppo"), model=model, env=env_cfg, experiment="rg_feedback")
            path = save_policy(tmp_path / "policy.pt", actor.state_dict(), dataclasses.asdict(cfg), fingerprint(sim))
            loaded = load_policy_method(path).policy(td.clone())["action"]
    finally:
        env.close()
    assert not torch.equal(ours, td[BASE_KEY])
    torch.testing.assert_close(loaded, ours)


def test_an_actor_that_reads_a_base_needs_one():
    _, sim, _ = scenario_preset("lanedrop_eidm_peak_wide")
    env = episode_env(EnvConfig(sim=sim), [20001])
    try:
        with pytest.raises(ConfigError, match=r"model.actor_base=True.*without a base controller"):
            build_actor_critic(ModelConfig(squash="clip", actor_base=True), env, lane_adjacency(sim))
    finally:
        env.close()


def test_bad_base_settings_are_refused_by_name():
    with pytest.raises(ConfigError, match=r"env.base.controller='bogus'.*one of \[.*'switch'"):
        BaseConfig("bogus")
    with pytest.raises(ConfigError, match=r"env.base.settings=\['threshold'\].*settings of switch"):
        BaseConfig("switch", {"threshold": 0.1})
    with pytest.raises(ConfigError, match=r"env.base.settings.off=0.2 is not allowed"):
        BaseConfig("switch", {"on": 0.1, "off": 0.2})
    with pytest.raises(ConfigError, match="empty without env.base.controller"):
        BaseConfig(None, {"on": 0.1})
    with pytest.raises(ConfigError, match="env.shared_limit"):
        EnvConfig(base=BaseConfig("switch"), shared_limit=True)


def test_a_base_needs_a_ppo_residual_in_metres_per_second():
    _, sim, _ = scenario_preset("lanedrop_eidm_peak_wide")
    env = episode_env(EnvConfig(sim=sim, base=BaseConfig("switch", dict(SWITCH))), [20001])
    try:
        adjacency = lane_adjacency(sim)
        with pytest.raises(ConfigError, match="model.init_plan=.*null with a base controller"):
            build_actor_critic(ModelConfig(squash="clip", init_plan=SWITCH["plan"]), env, adjacency)
        with pytest.raises(ConfigError, match="model.squash='tanh'.*'clip' with a base controller"):
            build_actor_critic(ModelConfig(squash="tanh"), env, adjacency)
        with pytest.raises(ConfigError, match="env.base.controller.*null for TD3/DDPG"):
            build_actor_qvalue(ModelConfig(), env, adjacency)
    finally:
        env.close()


def test_the_env_layer_refuses_a_base_that_was_not_built():
    """envs.setup.configure takes the controller built above it (algorithms.base_controller)."""
    from dvs_rg.envs.merge_env import make_env
    from dvs_rg.envs.setup import configure

    _, sim, _ = scenario_preset("lanedrop_eidm_peak_wide")
    env = make_env(sim, demand_seeds=[20001])
    try:
        with pytest.raises(ConfigError, match=r"env.base.controller='switch'.*configure\(base=\.\.\.\)"):
            configure(env, EnvConfig(sim=sim, base=BaseConfig("switch", dict(SWITCH))), training=False)
    finally:
        env.close()
