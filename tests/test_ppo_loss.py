"""AdaptiveKLClipPPOLoss on hand-computed cases (no SUMO)."""

from __future__ import annotations

import math

import pytest
import torch
from tensordict import TensorDict
from torch import nn
from torchrl.data import Bounded
from torchrl.objectives.value import GAE

from dvs_rg.core.errors import ConfigError
from dvs_rg.models.graph import GraphStateEncoder
from dvs_rg.models.heads import GraphMLP, mlp
from dvs_rg.models.policy import make_actor_critic
from dvs_rg.objectives import AdaptiveKLClipPPOLoss
from dvs_rg.objectives.ppo import explained_variance

SPEC = Bounded(low=12.88, high=30.76, shape=(5,))
OBS = 6


class FirstColumn(nn.Module):
    """A critic whose value is the first observation entry: V(s) is set by hand."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x[..., :1]


#: The loss's settings as a run's config gives them (PPOConfig is their one home).
SETTINGS = ("clip_epsilon", "use_kl", "kl_coef", "kl_target", "beta_low", "beta_high", "alpha", "entropy_coeff",
            "critic_coeff")  # fmt: skip


def new_loss(actor, critic, **kwargs) -> AdaptiveKLClipPPOLoss:
    """The loss with :class:`PPOConfig`'s defaults, changed by ``kwargs``; the advantages as
    given (the run decides their scaling in one place, ``advantage_scaling``)."""
    from dvs_rg.config.algo_configs import PPOConfig

    defaults = {**{k: getattr(PPOConfig(), k) for k in SETTINGS}, "normalize_advantage": False}
    return AdaptiveKLClipPPOLoss(actor, critic, **{**defaults, **kwargs})


def make_loss(**kwargs) -> AdaptiveKLClipPPOLoss:
    torch.manual_seed(0)
    actor, critic = make_actor_critic(mlp(OBS, 10, [16]), FirstColumn(), "observation", SPEC)
    return new_loss(actor, critic, **kwargs)


def collect(loss: AdaptiveKLClipPPOLoss, n: int = 8, advantage: float = 1.0) -> TensorDict:
    """A batch as the collector leaves it (action, log-prob, loc, scale), plus advantage and target."""
    td = TensorDict({"observation": torch.randn(n, OBS)}, [n])
    with torch.no_grad():
        td = loss.actor_network(td)
        # re-score the stored action (for the tests that read it, old_log_prob="stored"): the
        # sample-time log-prob differs by float error (~1e-5) from
        # the one recovered through atanh, and the hand cases below want the ratio exactly 1
        td["action_log_prob"] = loss.actor_network.get_dist(td.copy()).log_prob(td["action"])
    td["advantage"] = torch.full((n, 1), advantage)
    td["value_target"] = td["observation"][:, :1].clone()
    return td


def with_ratio(td: TensorDict, ratio: float) -> TensorDict:
    """Shift the stored log-prob so that π/π_old = ratio for the (unchanged) current policy."""
    td = td.clone()
    td["action_log_prob"] = td["action_log_prob"] - math.log(ratio)
    return td


def actor_grad_norm(loss: AdaptiveKLClipPPOLoss) -> float:
    return sum(p.grad.abs().sum().item() for p in loss.actor_network.parameters() if p.grad is not None)


def normal_kl(mu0, s0, mu1, s1) -> torch.Tensor:
    """KL(N(mu0, s0) ‖ N(mu1, s1)), elementwise, written out."""
    return torch.log(s1 / s0) + (s0**2 + (mu0 - mu1) ** 2) / (2 * s1**2) - 0.5


@pytest.mark.parametrize(
    ("ratio", "adv", "expected", "clipped"),
    [
        (1.5, 1.0, -1.2, True),  # r·A = 1.5 clipped at (1 + 0.2)·A
        (1.1, 1.0, -1.1, False),  # inside the trust region
        (0.5, -1.0, 0.8, True),  # negative A: clipped at (1 - 0.2)·A
        (1.5, -1.0, 1.5, False),  # min keeps the pessimistic unclipped term
        (0.5, 1.0, -0.5, False),
    ],
)
def test_clipped_surrogate(ratio: float, adv: float, expected: float, clipped: bool) -> None:
    loss = make_loss(use_kl=False, old_log_prob="stored")
    out = loss(with_ratio(collect(loss, advantage=adv), ratio))
    assert out["loss_objective"].item() == pytest.approx(expected, rel=1e-5)
    assert out["ratio"].item() == pytest.approx(ratio, rel=1e-5)
    assert out["clip_fraction"].item() == (1.0 if ratio in (1.5, 0.5) else 0.0)
    out["loss_objective"].backward()
    assert (actor_grad_norm(loss) == 0) == clipped  # a clipped sample passes no gradient


def test_clip_off_gives_the_plain_surrogate() -> None:
    loss = make_loss(clip_epsilon=None, use_kl=False, old_log_prob="stored")
    out = loss(with_ratio(collect(loss), 1.5))
    assert out["loss_objective"].item() == pytest.approx(-1.5, rel=1e-5)
    assert out["clip_fraction"].item() == 0.0
    out["loss_objective"].backward()
    assert actor_grad_norm(loss) > 0


def test_kl_term_is_lambda_times_the_analytic_normal_kl() -> None:
    loss = make_loss(kl_coef=0.2)
    td = collect(loss, n=16, advantage=0.0)  # zero advantage: loss_objective is the KL term alone
    new_loc, new_scale = td["loc"].clone(), td["scale"].clone()
    td["loc"] = new_loc + torch.linspace(-0.4, 0.4, 5)
    td["scale"] = new_scale * 1.4
    expected_kl = normal_kl(td["loc"], td["scale"], new_loc, new_scale).sum(-1).mean()
    out = loss(td)
    assert out["kl"].item() == pytest.approx(expected_kl.item(), rel=1e-5)
    assert out["loss_objective"].item() == pytest.approx(0.2 * expected_kl.item(), rel=1e-5)
    assert out["kl_coef"].item() == pytest.approx(0.2)
    out["loss_objective"].backward()
    assert actor_grad_norm(loss) > 0  # the penalty pulls the policy back to π_old
    # the batch is left as collected: the loss evaluates the policy on a shallow copy
    assert torch.equal(td["scale"], new_scale * 1.4)


def test_kl_off_gives_plain_clipped_ppo_and_still_reports_kl() -> None:
    loss = make_loss(use_kl=False)
    td = collect(loss, advantage=0.0)
    td["loc"] = td["loc"] + 0.5
    out = loss(td)
    assert out["loss_objective"].item() == 0.0
    assert out["kl"].item() > 0
    del td["loc"], td["scale"]
    assert "kl" not in loss(td)  # no old parameters: no KL, and none needed
    with pytest.raises(KeyError, match="loc"):
        make_loss(use_kl=True)(td)


def test_zero_initial_lambda_stays_zero() -> None:
    loss = make_loss(kl_coef=0.0)
    assert loss.update_kl_coef(1.0) == 0.0
    td = collect(loss, advantage=0.0)
    td["loc"] = td["loc"] + 0.5
    assert loss(td)["loss_objective"].item() == 0.0


def test_pre_tanh_kl_equals_the_tanh_normal_kl() -> None:
    """The KL invariance the loss relies on, checked by Monte Carlo on the squashed distributions."""
    torch.manual_seed(0)
    loss = make_loss()
    td = TensorDict({"observation": 0.1 * torch.randn(4, OBS)}, [4])
    with torch.no_grad():
        td = loss.actor_network(td)
        new = loss.actor_network.get_dist(td.copy())
        td["loc"] = td["loc"] + 0.3
        td["scale"] = td["scale"] * 0.8
        old = loss.actor_network.build_dist_from_params(td)
        x = old.sample((40000,))
        mc = (old.log_prob(x) - new.log_prob(x)).mean(0)
    analytic = normal_kl(
        td["loc"], td["scale"], new.base_dist.base_dist.loc, new.base_dist.base_dist.scale
    ).sum(-1)
    torch.testing.assert_close(mc, analytic, rtol=0.05, atol=0.01)


@pytest.mark.parametrize(
    ("mean_kl", "factor"),
    [
        (0.03, 1.5),  # > β_high · target = 0.02: λ·α
        (0.0201, 1.5),
        (0.004, 1 / 1.5),  # < β_low · target = 0.005: λ/α
        (0.0, 1 / 1.5),
        (0.01, 1.0),  # in the dead band: unchanged
        (0.02, 1.0),  # the thresholds themselves are in the band
        (0.005, 1.0),
    ],
)
def test_lambda_rule(mean_kl: float, factor: float) -> None:
    loss = make_loss(kl_coef=0.2, kl_target=0.01, beta_low=0.5, beta_high=2.0, alpha=1.5)
    assert loss.update_kl_coef(mean_kl) == pytest.approx(0.2 * factor)
    assert loss.kl_coef.item() == pytest.approx(0.2 * factor)


def test_lambda_compounds_over_iterations_and_resets() -> None:
    loss = make_loss(kl_coef=0.2, alpha=2.0)
    for _ in range(3):
        loss.update_kl_coef(torch.tensor(1.0))
    assert loss.kl_coef.item() == pytest.approx(1.6)
    loss.reset()
    assert loss.kl_coef.item() == pytest.approx(0.2)


def test_lambda_is_fixed_when_adaptation_or_kl_is_off() -> None:
    assert make_loss(adaptive_kl=False).update_kl_coef(1.0) == pytest.approx(0.2)
    assert make_loss(use_kl=False).update_kl_coef(0.0) == pytest.approx(0.2)
    with pytest.raises(ValueError):
        make_loss().update_kl_coef(float("nan"))


def test_forward_does_not_adapt_lambda() -> None:
    loss = make_loss()
    td = collect(loss, advantage=0.0)
    td["loc"] = td["loc"] + 2.0  # a huge KL
    loss(td)
    assert loss.kl_coef.item() == pytest.approx(0.2)


def test_lambda_is_saved_in_the_state_dict() -> None:
    loss = make_loss()
    loss.update_kl_coef(1.0)
    state = loss.state_dict()
    assert state["kl_coef"].item() == pytest.approx(0.3)
    fresh = make_loss()
    fresh.load_state_dict(state)
    assert fresh.kl_coef.item() == pytest.approx(0.3)
    fresh.kl_coef = 0.05  # schedulable: assigned in place, still a buffer
    assert "kl_coef" in dict(fresh.named_buffers()) and fresh.kl_coef.item() == pytest.approx(0.05)


def test_critic_loss_and_explained_variance_on_a_hand_case() -> None:
    loss = make_loss(critic_coeff=0.5)
    td = collect(loss, n=4)
    td["observation"][:, 0] = torch.tensor([1.0, 2.0, 3.0, 5.0])  # V(s)
    td["value_target"] = torch.tensor([[1.0], [2.0], [3.0], [4.0]])
    out = loss(td)
    # residuals 0, 0, 0, -1: Var = 0.1875, Var(target) = 1.25 → 1 - 0.15
    assert out["explained_variance"].item() == pytest.approx(0.85)
    assert out["loss_critic"].item() == pytest.approx(0.5 * 0.25)
    assert make_loss(critic_coeff=0.5, half_mse=True)(td)["loss_critic"].item() == pytest.approx(0.5 * 0.125)
    assert math.isnan(explained_variance(torch.rand(5, 1), torch.ones(5, 1)).item())


def test_entropy_term_and_detached_diagnostics() -> None:
    loss = make_loss(entropy_coeff=0.01, samples_mc_entropy=4)
    out = loss(collect(loss))
    assert out["loss_entropy"].item() == pytest.approx(-0.01 * out["entropy"].item(), rel=1e-5)
    assert out["loss_entropy"].requires_grad
    assert out["loss_objective"].requires_grad
    for key in ("kl", "kl_approx", "clip_fraction", "entropy", "ratio", "explained_variance", "kl_coef"):
        assert out[key].shape == () and not out[key].requires_grad, key
    assert out["kl_approx"].item() == pytest.approx(0.0, abs=1e-6)  # unchanged policy
    assert set(out.keys()) == set(loss.out_keys)


def test_advantage_is_required_not_computed() -> None:
    loss = make_loss()
    td = collect(loss)
    del td["advantage"]
    with pytest.raises(KeyError, match="advantage"):
        loss(td)
    td["adv"] = torch.ones(8, 1)
    loss.set_keys(advantage="adv")
    assert loss(td)["loss_objective"].item() == pytest.approx(-1.0, rel=1e-5)


def test_normalized_advantage() -> None:
    loss = make_loss(use_kl=False, clip_epsilon=None, normalize_advantage=True)
    td = collect(loss, n=8)
    td["advantage"] = torch.arange(8.0).unsqueeze(-1) * 10
    assert loss(td)["loss_objective"].item() == pytest.approx(0.0, abs=1e-5)  # mean 0 after scaling


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"clip_epsilon": 0.0}, "clip_epsilon"),
        ({"alpha": 1.0}, "alpha"),
        ({"beta_low": 3.0}, "beta_low"),
        ({"kl_target": 0.0}, "kl_target"),
        ({"kl_coef": -1.0}, "kl_coef"),
    ],
)
def test_bad_constants_are_refused(kwargs: dict, name: str) -> None:
    with pytest.raises(ConfigError, match=name):
        make_loss(**kwargs)


def test_graph_actor_with_gae_on_a_time_batch() -> None:
    """Collector-shaped [B, T] batch → GAE outside the loss → losses → gradients everywhere."""
    torch.manual_seed(0)
    n = 22
    e = (torch.rand(n, n) < 0.2).float().fill_diagonal_(0)
    actor, critic = make_actor_critic(
        GraphMLP(GraphStateEncoder(e, 2, 3), [16], 10),
        GraphMLP(GraphStateEncoder(e, 2, 3), [16], 1),
        "lane_nodes",
        SPEC,
    )
    b, t = 2, 6
    td = TensorDict(
        {
            "lane_nodes": torch.rand(b, t, n, 2),
            "next": {
                "lane_nodes": torch.rand(b, t, n, 2),
                "reward": torch.randn(b, t, 1),
                "done": torch.zeros(b, t, 1, dtype=torch.bool),
                "terminated": torch.zeros(b, t, 1, dtype=torch.bool),
            },
        },
        [b, t],
    )
    with torch.no_grad():
        actor(td)
        GAE(gamma=0.99, lmbda=0.95, value_network=critic)(td)
    loss = new_loss(actor, critic, entropy_coeff=0.01)
    out = loss(td)
    total = out["loss_objective"] + out["loss_critic"] + out["loss_entropy"]
    total.backward()
    for name, p in [*actor.named_parameters(), *critic.named_parameters()]:
        assert p.grad is not None and p.grad.abs().sum() > 0, name
    assert out["ratio"].item() == pytest.approx(1.0, abs=1e-4)
    assert out["kl"].item() == pytest.approx(0.0, abs=1e-6)


class ConstantHead(nn.Module):
    """loc on every lane set by hand, pre-tanh std about 1: a policy that saturates tanh."""

    def __init__(self, loc: float) -> None:
        super().__init__()
        self.loc = loc
        self.shift = nn.Parameter(torch.zeros(1))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        n = x.shape[:-1]
        return torch.cat(
            [torch.full((*n, 5), self.loc) + self.shift, torch.full((*n, 5), 0.0) + self.shift], -1
        )


@pytest.mark.parametrize("loc", [0.0, 4.0, 6.0, 8.0])
def test_an_unchanged_policy_has_ratio_one_and_no_clipping_even_where_tanh_saturates(loc):
    torch.manual_seed(0)
    actor, critic = make_actor_critic(ConstantHead(loc), FirstColumn(), "observation", SPEC)
    td = TensorDict({"observation": torch.randn(2000, OBS)}, [2000])
    with torch.no_grad():
        td = actor(td)  # action_log_prob scored at the exact pre-tanh sample, as in collection
    td["advantage"] = torch.ones(2000, 1)
    td["value_target"] = td["observation"][:, :1].clone()
    out = new_loss(actor, critic)(td)
    assert out["clip_fraction"].item() == 0.0
    assert out["ratio"].item() == pytest.approx(1.0, abs=1e-6) and out["kl"].item() == pytest.approx(
        0.0, abs=1e-7
    )
    if loc >= 6.0:  # the collector's log-prob is not the one the loss can recover: it would clip
        stored = new_loss(actor, critic, old_log_prob="stored")(td)
        assert stored["clip_fraction"].item() > 0.1


def test_old_log_prob_choice_is_validated():
    with pytest.raises(ConfigError, match="old_log_prob='collector' is not allowed"):
        make_loss(old_log_prob="collector")
