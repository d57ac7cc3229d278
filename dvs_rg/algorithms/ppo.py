"""PPO for the merge: networks sized from the env's specs, GAE, minibatch epochs, λ rule."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import torch
from tensordict import TensorDictBase
from torch import nn
from torchrl.envs import EnvBase
from torchrl.objectives.value import GAE

from dvs_rg.config import AlgoConfig, ModelConfig
from dvs_rg.errors import check
from dvs_rg.models.deterministic import ACTIVATIONS
from dvs_rg.models.graph import GraphStateEncoder
from dvs_rg.models.heads import GraphMLP, mlp
from dvs_rg.models.policy import make_actor_critic
from dvs_rg.objectives.ppo import AdaptiveKLClipPPOLoss

STATES = ("graph", "flat", "density")
#: The observation key each state reads.
STATE_KEYS = {"graph": "lane_nodes", "flat": "observation", "density": "density"}


def state_input(model: ModelConfig, env: EnvBase, adjacency: torch.Tensor):
    """``(in_key, encoder_factory, features)`` of ``model.state``: the graph state gets a
    factory of graph encoders on E, a flat state its number of inputs."""
    check(model.state in STATES, "model.state", model.state, f"one of {STATES}")
    in_key = STATE_KEYS[model.state]
    if model.state != "graph":
        return in_key, None, env.observation_spec_unbatched[in_key].shape[-1]

    def encoder() -> GraphStateEncoder:
        return GraphStateEncoder(
            adjacency, 2, model.embed_dim, self_loops=model.self_loops, normalize=model.normalize_adjacency
        )

    return in_key, encoder, None


def build_actor_critic(model: ModelConfig, env: EnvBase, adjacency: torch.Tensor):
    """Actor and critic for ``env``; ``model.state`` picks the graph, flat or density state."""
    action_spec = env.full_action_spec_unbatched["action"]
    act_dim = action_spec.shape[-1]
    activation = ACTIVATIONS[model.activation]
    critic_hidden = model.critic_hidden if model.critic_hidden is not None else model.hidden
    in_key, encoder, features = state_input(model, env, adjacency)
    if encoder is not None:
        actor_encoder = encoder()
        critic_encoder = actor_encoder if model.share_encoder else encoder()
        actor_net: nn.Module = GraphMLP(actor_encoder, model.hidden, 2 * act_dim, activation)
        critic_net: nn.Module = GraphMLP(critic_encoder, critic_hidden, 1, activation)
    else:
        actor_net = mlp(features, 2 * act_dim, model.hidden, activation)
        critic_net = mlp(features, 1, critic_hidden, activation)
    _init_mean(actor_net, action_spec, model.init_limit)
    return make_actor_critic(
        actor_net, critic_net, in_key, action_spec, scale_mapping=f"biased_softplus_{model.init_std}"
    )


def _init_mean(actor_net: nn.Module, action_spec, init_limit: float | None) -> None:
    """Start the policy's mean at ``init_limit`` on every lane, nearly independent of the state."""
    if init_limit is None:
        return
    low, high = float(action_spec.space.low.min()), float(action_spec.space.high.max())
    check(low < init_limit < high, "model.init_limit", init_limit, f"a speed inside ({low}, {high}) m/s")
    last = [m for m in actor_net.modules() if isinstance(m, nn.Linear)][-1]
    act_dim = action_spec.shape[-1]
    u = (init_limit - low) / (high - low)
    with torch.no_grad():
        last.weight[:act_dim].mul_(0.01)
        last.bias[:act_dim].fill_(float(torch.atanh(torch.tensor(2 * u - 1))))


@dataclass
class PPO:
    """Loss, advantage estimator and optimiser of one PPO run."""

    loss: AdaptiveKLClipPPOLoss
    advantage: GAE
    optimizer: torch.optim.Optimizer
    config: AlgoConfig
    actor: nn.Module

    @classmethod
    def build(cls, actor, critic, config: AlgoConfig) -> PPO:
        loss = AdaptiveKLClipPPOLoss(
            actor,
            critic,
            clip_epsilon=config.clip_epsilon,
            use_kl=config.use_kl,
            kl_coef=config.kl_coef if config.use_kl else 0.0,
            kl_target=config.kl_target,
            beta_low=config.beta_low,
            beta_high=config.beta_high,
            alpha=config.alpha,
            entropy_coeff=config.entropy_coeff,
            critic_coeff=config.critic_coeff,
            normalize_advantage=config.normalize_advantage and config.advantage_norm == "batch",
        )
        advantage = GAE(gamma=config.gamma, lmbda=config.gae_lambda, value_network=critic, average_gae=False)
        critic_params = list(critic.parameters())
        shared = {id(p) for p in critic_params}
        actor_params = [p for p in actor.parameters() if id(p) not in shared]
        optimizer = torch.optim.Adam(
            [{"params": actor_params, "lr": config.lr}, {"params": critic_params, "lr": config.critic_lr}]
        )
        return cls(loss, advantage, optimizer, config, actor)

    def epochs(
        self, flat: TensorDictBase, generator: torch.Generator, after_step: Callable[[], None] | None = None
    ) -> dict[str, float]:
        """The minibatch epochs on a flat batch that holds its advantages; the mean losses,
        and ``gradient_steps`` (fewer than epochs × minibatches once ``kl_stop`` binds).
        ``after_step`` is called after each gradient step (benchmarks/ppo_trust_region.py)."""
        c = self.config
        n = flat.shape[0]
        sums: dict[str, float] = {}
        count = 0
        for _ in range(c.epochs):
            order = torch.randperm(n, generator=generator)
            for start in range(0, n, c.minibatch_size):
                out = self.loss(flat[order[start : start + c.minibatch_size]])
                kl = float(out.get("kl", out["kl_approx"]))
                if c.kl_stop is not None and kl > c.kl_stop * c.kl_target:
                    # this minibatch is already outside the trust region: stop the iteration
                    return _means(sums, count)
                total = out["loss_objective"] + out["loss_critic"] + out["loss_entropy"]
                self.optimizer.zero_grad()
                total.backward()
                # actor and critic are clipped apart: the critic's large early gradients must
                # not shrink the policy's step
                grad = 0.0
                for group in self.optimizer.param_groups:
                    grad += float(nn.utils.clip_grad_norm_(group["params"], c.max_grad_norm))
                self.optimizer.step()
                for key, value in out.items():
                    sums[key] = sums.get(key, 0.0) + float(value.detach())
                sums["grad_norm"] = sums.get("grad_norm", 0.0) + float(grad)
                count += 1
                if after_step is not None:
                    after_step()
        return _means(sums, count)

    @property
    def policy(self):
        """The collecting policy (samples from π)."""
        return self.actor

    def state_dict(self) -> dict:
        return {"loss": self.loss.state_dict(), "optimizer": self.optimizer.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        self.loss.load_state_dict(state["loss"])
        self.optimizer.load_state_dict(state["optimizer"])

    def set_progress(self, iteration: int) -> None:
        """Learning rates for ``iteration`` (0-based): linear decay to 0 with ``anneal_lr``."""
        c = self.config
        frac = 1.0 - iteration / c.iterations if c.anneal_lr else 1.0
        for group, lr in zip(self.optimizer.param_groups, (c.lr, c.critic_lr), strict=True):
            group["lr"] = frac * lr

    def update(self, batch: TensorDictBase, generator: torch.Generator) -> dict[str, float]:
        """Minibatch epochs on one iteration's batch; λ adapts once from the mean KL. The
        epochs stop early once a minibatch's KL passes ``kl_stop`` × ``kl_target``."""
        c = self.config
        batch = batch.clone()
        batch["next", "reward"] = (batch["next", "reward"] - c.reward_loc) / c.reward_scale
        with torch.no_grad():
            self.advantage(batch)
        if c.advantage_norm == "seed":
            batch["advantage"] = normalize_per_seed(batch["advantage"], batch["demand_seed"])
        flat = batch.reshape(-1)
        stats = self.epochs(flat, generator)
        with torch.no_grad():
            final = self.loss(flat)  # KL of the updated policy against the collecting one
        stats["kl_iteration"] = float(final.get("kl", final["kl_approx"]))
        stats["kl_coef"] = self.loss.update_kl_coef(stats["kl_iteration"]) if c.use_kl else 0.0
        stats["lr"] = self.optimizer.param_groups[0]["lr"]
        return stats


def _means(sums: dict[str, float], count: int) -> dict[str, float]:
    return {**{k: v / max(count, 1) for k, v in sums.items()}, "gradient_steps": float(count)}


def normalize_per_seed(advantage: torch.Tensor, demand_seed: torch.Tensor) -> torch.Tensor:
    """``advantage`` standardised within the steps of each demand seed (one seed's episodes
    share a mean and a spread that come from the demand, not from the policy)."""
    out = advantage.clone()
    seeds = demand_seed.expand_as(advantage)
    for seed in torch.unique(seeds):
        mask = seeds == seed
        values = advantage[mask]
        std = values.std() if values.numel() > 1 else values.new_tensor(1.0)
        out[mask] = (values - values.mean()) / (std + 1e-8)
    return out
