"""Issue 35's guards on PPO: σ cannot be left without a gradient by construction, the "clip"
action path has no flat ends, hidden saturation is measured, and a planted bandit whose best
action flips with a state feature is learnt on both branches."""

from __future__ import annotations

import itertools
import math

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import Bounded
from torchrl.envs.utils import ExplorationType, set_exploration_type

from dvs_rg.algorithms.ppo import PPO, _init_mean, scale_parameter
from dvs_rg.config.algo_configs import sigma_blind
from dvs_rg.config.schemas import PPOConfig
from dvs_rg.core.errors import ConfigError
from dvs_rg.models.diagnostics import saturation
from dvs_rg.models.heads import mlp
from dvs_rg.models.policy import make_actor_critic
from dvs_rg.training.validation import beats

LOW, HIGH = 12.88, 30.76
SPEC = Bounded(LOW, HIGH, shape=(2,))
TIMES = [3000 + 30 * k for k in range(6)]


def _ppo(config: PPOConfig, squash: str = "tanh", state_independent: bool = True, features: int = 3,
         init_std: float = 0.5, hidden: int = 16) -> PPO:  # fmt: skip
    torch.manual_seed(0)
    net = mlp(features, 2 if state_independent else 4, [hidden])
    _init_mean(net, SPEC, 28.0, scale_rows=not state_independent, squash=squash)
    actor, critic = make_actor_critic(
        net, mlp(features, 1, [hidden]), "observation", SPEC, state_independent_scale=state_independent,
        scale_mapping=f"biased_softplus_{init_std}", init_scale=init_std, squash=squash,
    )  # fmt: skip
    return PPO.build(actor, critic, config)


def _episodes(ppo: PPO, workers: int = 4, seed: int = 0) -> TensorDict:
    """``workers`` episodes of len(TIMES) steps collected by ``ppo.policy``; workers 2k and
    2k+1 share a demand seed; reward −‖a − (15, 25)‖² / 100 a step."""
    torch.manual_seed(seed)
    steps = []
    for t in TIMES:
        td = TensorDict({"observation": torch.randn(workers, 3), "time": torch.full((workers, 1), t)}, [workers])
        with torch.no_grad():
            steps.append(ppo.policy(td))
    batch = torch.stack(steps, 1)
    batch["demand_seed"] = (torch.arange(workers) // 2).reshape(workers, 1, 1).expand(workers, len(TIMES), 1)
    reward = -((batch["action"] - torch.tensor([15.0, 25.0])) ** 2).sum(-1, keepdim=True) / 100
    done = torch.zeros(workers, len(TIMES), 1, dtype=torch.bool)
    done[:, -1] = True
    batch["next"] = TensorDict({"observation": batch["observation"], "time": batch["time"] + 30, "reward": reward,
                                "done": done, "terminated": torch.zeros_like(done), "truncated": done},
                               [workers, len(TIMES)])  # fmt: skip
    return batch


CONFIGS = [
    dict(exploration=e, antithetic=a, advantage=adv)
    for e, a, adv in itertools.product(("step", "episode", "ar1"), (False, True), ("gae", "paired"))
]


@pytest.mark.parametrize("settings", CONFIGS, ids=lambda s: "-".join(str(v) for v in s.values()))
def test_no_configuration_leaves_sigma_without_a_gradient(settings):
    blind = settings["antithetic"] and settings["advantage"] == "paired" and settings["exploration"] != "step"
    if not blind:
        assert not sigma_blind(PPOConfig(**settings))
        ppo = _ppo(PPOConfig(**settings))
        flat, _ = ppo.prepare(_episodes(ppo))
        out = ppo.loss(flat)
        out["loss_objective"].backward()
        grad = scale_parameter(ppo.actor).grad
        assert grad is not None and float(grad.abs().max()) > 1e-4, grad
        return
    # the pair's log-σ gradient is Σ (ε² - 1)(D - D) = 0: the config must refuse to run unscheduled
    with pytest.raises(ConfigError, match="sigma_schedule"):
        PPOConfig(**settings)
    ppo = _ppo(PPOConfig(**settings, sigma_schedule=[1.0, 0.2], iterations=5))
    assert not scale_parameter(ppo.actor).requires_grad  # frozen: the schedule sets it, not Adam
    seen = []
    for i in range(5):
        ppo.set_progress(i)
        ppo.update(_episodes(ppo, seed=i), torch.Generator().manual_seed(i))
        seen.append(float(scale_parameter(ppo.actor).exp().mean()))
    torch.testing.assert_close(torch.tensor(seen), torch.tensor([1.0, 0.8, 0.6, 0.4, 0.2]), atol=1e-6, rtol=0)


def test_a_schedule_needs_a_state_independent_std():
    with pytest.raises(ConfigError, match="state_independent_scale"):
        _ppo(PPOConfig(sigma_schedule=[1.0, 0.2]), state_independent=False)
    with pytest.raises(ConfigError, match="sigma_schedule"):
        PPOConfig(sigma_schedule=[1.0, -0.1])


def test_the_clip_path_has_no_flat_ends():
    """A mean near v_min moves a sampled limit as much per unit of noise as one in the middle:
    the gradient of the log-likelihood in the mean does not vanish at the ends."""
    ppo = _ppo(PPOConfig(), squash="clip")
    td = TensorDict({"observation": torch.zeros(1, 3)}, [1])
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        start = ppo.actor(td.clone())["action"][0]
    torch.testing.assert_close(start, torch.tensor([28.0, 28.0]), atol=0.05, rtol=0)
    half = (HIGH - LOW) / 2
    dist = ppo.actor.get_dist(ppo.actor.module[0](td.clone()))
    torch.testing.assert_close(dist.stddev[0], torch.full((2,), 0.5 * half), atol=1e-4, rtol=0)
    draws = dist.sample((4000,))
    assert (draws > HIGH).any()  # sampled unbounded: the env clips and counts them
    # the spread of the posted limit per unit of pre-squash std, at a mean 0.1 m/s above v_min
    tanh = _ppo(PPOConfig(), squash="tanh")
    spread = {}
    for path, squash in ((ppo, "clip"), (tanh, "tanh")):
        params = path.actor.module[0](td.clone())
        unit = 2 * 0.1 / (HIGH - LOW) - 1
        params["loc"] = torch.full((1, 2), LOW + 0.1) if squash == "clip" else torch.full((1, 2), math.atanh(unit))
        spread[squash] = path.actor.build_dist_from_params(params).sample((4000,)).clamp(LOW, HIGH).std(0)
    # the same std (0.5) moves the posted limit by ~2.7 m/s through the clip, ~0.2 through tanh's end
    assert float(spread["clip"].min()) > 10 * float(spread["tanh"].max()), spread


def test_saturation_counts_saturated_and_dead_units():
    net = torch.nn.Sequential(torch.nn.Linear(2, 3), torch.nn.Tanh(), torch.nn.Linear(3, 2), torch.nn.ReLU())
    with torch.no_grad():
        net[0].weight.copy_(torch.tensor([[100.0, 0.0], [0.0, 0.0], [1.0, 0.0]]))
        net[0].bias.zero_()
        net[2].weight.copy_(torch.tensor([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]))
        net[2].bias.copy_(torch.tensor([-1.0, 0.0]))
    from tensordict.nn import TensorDictModule

    module = TensorDictModule(net, in_keys=["x"], out_keys=["y"])
    x = torch.tensor([[1.0, 0.0], [-1.0, 0.0], [0.5, 0.0], [-0.5, 0.0]])
    stats = saturation(module, TensorDict({"x": x}, [4]))
    # unit 0 is at |tanh(±100)|, |tanh(±50)| on every sample; units 1 and 2 never
    assert stats["saturation_layer0"] == pytest.approx(4 / 12)
    assert stats["dead_units_layer0"] == pytest.approx(1 / 3)
    # ReLU unit 0 is -1 always (dead); unit 1 is tanh(x) > 0 on half the samples
    assert stats["saturation_layer1"] == pytest.approx((4 + 2) / 8)
    assert stats["dead_units_layer1"] == pytest.approx(1 / 2)


def _branch_batch(ppo: PPO, n: int = 200) -> TensorDict:
    """One-step episodes whose best limits flip with the sign of feature 0: (15, 15) when it
    is positive, (28, 28) when negative; reward −‖a − best‖² / 100."""
    sign = torch.where(torch.rand(n, 1, 1) < 0.5, -1.0, 1.0)
    obs = torch.cat([sign, 0.1 * torch.randn(n, 1, 2)], -1)
    td = TensorDict({"observation": obs, "demand_seed": torch.zeros(n, 1, 1, dtype=torch.int64)}, [n, 1])
    with torch.no_grad():
        td = ppo.actor(td)
    best = torch.where(sign > 0, 15.0, 28.0).expand(n, 1, 2)
    reward = -((td["action"] - best) ** 2).sum(-1, keepdim=True) / 100
    flag = torch.ones(n, 1, 1, dtype=torch.bool)
    td["next"] = TensorDict(
        {"observation": obs, "reward": reward, "done": flag, "terminated": flag, "truncated": ~flag}, [n, 1]
    )
    return td


@pytest.mark.parametrize("squash", ["tanh", "clip"])
def test_a_planted_bandit_whose_best_action_flips_is_learnt_on_both_branches(squash):
    """The start (28 m/s everywhere) is one branch's answer; the other (15 m/s, 0.5 half-ranges
    from v_min) must be found from the state, and the network must stay alive doing it."""
    ppo = _ppo(PPOConfig(lr=3e-3, anneal_lr=False, reward_loc=0.0, epochs=10), squash=squash, init_std=0.5)
    torch.manual_seed(1)
    for i in range(40):
        stats = ppo.update(_branch_batch(ppo), torch.Generator().manual_seed(i))
    probe = TensorDict({"observation": torch.tensor([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])}, [2])
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        action = ppo.actor(probe)["action"]
    torch.testing.assert_close(action[0], torch.tensor([15.0, 15.0]), atol=1.5, rtol=0)
    torch.testing.assert_close(action[1], torch.tensor([28.0, 28.0]), atol=1.5, rtol=0)
    assert stats["dead_units_layer0"] < 0.5
    assert {"scale_lane0", "scale_lane1", "saturation_layer0"} <= stats.keys()


def test_correlated_noise_drives_the_clip_path_with_its_own_log_prob():
    ppo = _ppo(PPOConfig(exploration="episode"), squash="clip")
    batch = _episodes(ppo, workers=2)
    noise = (batch["action"] - batch["loc"]) / batch["scale"]
    torch.testing.assert_close(noise[:, 1:], noise[:, :1].expand_as(noise[:, 1:]), atol=1e-4, rtol=0)
    dist = ppo.actor.build_dist_from_params(batch)
    torch.testing.assert_close(batch["action_log_prob"], dist.log_prob(batch["action"]), atol=1e-5, rtol=0)


def test_a_candidate_must_beat_the_best_by_the_paired_margin():
    best = [-100.0, -120.0, -90.0, -110.0]
    noisy = [b + d for b, d in zip(best, [3.0, -2.0, 2.5, -1.0], strict=True)]  # +0.625, se 1.2
    steady = [b + 0.5 for b in best]
    assert beats(best, None, 2.0)
    assert beats(noisy, best, 0.0) and not beats(noisy, best, 1.0)
    assert beats(steady, best, 2.0)  # a small gain on every seed clears any margin
    assert not beats(best, best, 0.0)
    with pytest.raises(ValueError, match="not paired"):
        beats(best[:3], best, 0.0)
