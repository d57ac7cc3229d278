"""PPO.update on a synthetic bandit: the mean reaches a planted optimum far from its start,
λ stays bounded under the KL early stop, the critic's epochs outlive the actor's stop, and the
paired advantage is the partner's return-to-go difference."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import Bounded
from torchrl.envs.utils import ExplorationType, set_exploration_type

from dvs_rg.algorithms.ppo import PPO, _init_mean, paired_advantage
from dvs_rg.config.schemas import PPOConfig
from dvs_rg.models.heads import mlp
from dvs_rg.models.policy import make_actor_critic
from dvs_rg.objectives.ppo import AdaptiveKLClipPPOLoss

LOW, HIGH = 12.88, 30.76
#: The planted optimum: lane 0 near v_min, lane 1 inside the range, both far from the 28 m/s start.
OPTIMUM = (15.0, 25.0)


def _ppo(config: PPOConfig, state_independent: bool = False) -> PPO:
    torch.manual_seed(0)
    spec = Bounded(LOW, HIGH, shape=(2,))
    net = mlp(3, 2 if state_independent else 4, [16])
    _init_mean(net, spec, 28.0, scale_rows=not state_independent)
    actor, critic = make_actor_critic(
        net, mlp(3, 1, [16]), "observation", spec, state_independent_scale=state_independent,
        scale_mapping="biased_softplus_0.5", init_scale=0.5,
    )  # fmt: skip
    return PPO.build(actor, critic, config)


def _bandit_batch(ppo: PPO, n: int = 160) -> TensorDict:
    """``n`` one-step episodes; reward −‖a − optimum‖² / 100."""
    obs = torch.randn(n, 1, 3)
    td = TensorDict({"observation": obs, "demand_seed": torch.zeros(n, 1, 1, dtype=torch.int64)}, [n, 1])
    with torch.no_grad():
        td = ppo.actor(td)
    reward = -((td["action"] - torch.tensor(OPTIMUM)) ** 2).sum(-1, keepdim=True) / 100
    flag = torch.ones(n, 1, 1, dtype=torch.bool)
    td["next"] = TensorDict(
        {"observation": obs, "reward": reward, "done": flag, "terminated": flag, "truncated": ~flag}, [n, 1]
    )
    return td


def _mean_limit(ppo: PPO) -> torch.Tensor:
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        return ppo.actor(TensorDict({"observation": torch.zeros(1, 3)}, [1]))["action"][0]


@pytest.mark.parametrize("state_independent", [False, True])
def test_the_paper_rule_reaches_a_planted_optimum_and_lambda_stays_bounded(state_independent):
    # lr 3e-3: large steps, so the KL early stop binds and the final KL often lands above
    # β_high·target; λ used to ratchet 0.2 → 0.45 → ... → 3.4-5.1 here in 25 iterations
    ppo = _ppo(PPOConfig(lr=3e-3, anneal_lr=False), state_independent)
    torch.manual_seed(1)
    lambdas, stops = [], 0
    for i in range(25):
        stats = ppo.update(_bandit_batch(ppo), torch.Generator().manual_seed(i))
        lambdas.append(stats["kl_coef"])
        stops += stats["kl_stopped"]
    assert stops > 0  # the early stop did bind: this is the case that ratcheted
    assert max(lambdas) <= 0.2 * 1.5**2, lambdas
    mean = _mean_limit(ppo)
    torch.testing.assert_close(mean, torch.tensor(OPTIMUM), atol=1.5, rtol=0)


def test_lambda_is_lowered_but_not_raised_after_an_early_stop():
    loss = _ppo(PPOConfig()).loss
    assert loss.update_kl_coef(0.05, stopped=True) == pytest.approx(0.2)
    assert loss.update_kl_coef(0.05, stopped=False) == pytest.approx(0.3)
    assert loss.update_kl_coef(0.001, stopped=True) == pytest.approx(0.2)


def test_the_critic_trains_every_epoch_after_the_actor_stops():
    config = PPOConfig(epochs=4, minibatch_size=40, kl_stop=1e-6, lr=1e-2)
    ppo = _ppo(config)
    batch = _bandit_batch(ppo)
    critic_before = [p.detach().clone() for p in ppo.loss.critic_network.parameters()]
    stats = ppo.update(batch, torch.Generator().manual_seed(0))
    assert stats["kl_stopped"] == 1.0
    assert stats["gradient_steps"] < 2  # the actor stopped at once
    assert stats["critic_steps"] == 4 * 160 / 40
    after = [p.detach() for p in ppo.loss.critic_network.parameters()]
    moved = sum(float((p - q).abs().sum()) for p, q in zip(after, critic_before, strict=True))
    assert moved > 0
    assert stats["explained_variance_after"] > stats["explained_variance_before"]


def test_paired_advantage_is_the_partner_s_return_to_go_difference():
    gamma = 0.5
    reward = torch.tensor([[1.0, 2.0, 4.0], [0.0, 2.0, 0.0]]).unsqueeze(-1)
    done = torch.tensor([[False, True, False], [False, True, False]]).unsqueeze(-1)
    seeds = torch.full((2, 3, 1), 7)
    adv = paired_advantage(reward, done, seeds, gamma)
    # worker 0's returns: [1 + 0.5·2, 2, 4] (the done at step 1 ends the first episode); worker 1's: [1, 2, 0]
    torch.testing.assert_close(adv[0, :, 0], torch.tensor([1.0, 0.0, 4.0]))
    torch.testing.assert_close(adv[1], -adv[0])
    with pytest.raises(ValueError, match="paired_demand"):
        paired_advantage(reward, done, torch.tensor([7, 8]).view(2, 1, 1).expand(2, 3, 1), gamma)


def test_paired_advantages_are_scaled_by_a_running_std_kept_in_the_state():
    config = PPOConfig(advantage="paired", epochs=1)
    ppo = _ppo(config)
    batch = _bandit_batch(ppo, 8).reshape(2, 4)  # two partners, four steps each
    batch["next", "done"][:, :3] = False
    ppo.update(batch, torch.Generator().manual_seed(0))
    first = ppo.paired_scale_sq
    assert first > 0
    state = ppo.state_dict()
    fresh = _ppo(config)
    fresh.load_state_dict(state)
    assert fresh.paired_scale_sq == first
    assert isinstance(ppo.loss, AdaptiveKLClipPPOLoss) and not ppo.loss.normalize_advantage
