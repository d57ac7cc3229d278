"""TD3 and DDPG for the merge: torchrl's losses, replay buffer, exploration and soft updates.

One iteration's episodes go into the replay buffer (rewards centred like PPO's), then
``updates_per_step`` gradient steps per collected transition run on uniform minibatches.
TD3 (Fujimoto et al. 2018) moves the actor and the targets every ``policy_delay`` critic
steps and smooths the target action; DDPG (as Wu et al. 2020 use it) moves both every step.
Exploration is torchrl's :class:`AdditiveGaussianModule`, annealed over
``exploration_anneal_frames`` collected frames.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictSequential
from torch import nn
from torchrl.data import Composite, LazyTensorStorage, TensorDictReplayBuffer
from torchrl.envs import EnvBase
from torchrl.modules import AdditiveGaussianModule
from torchrl.objectives import DDPGLoss, SoftUpdate, TD3Loss

from dvs_rg.algorithms.ppo import state_input
from dvs_rg.config.schemas import ModelConfig, OffPolicyConfig
from dvs_rg.core.errors import check
from dvs_rg.envs.base_limits import BASE_KEY
from dvs_rg.models.deterministic import make_actor_qvalue

DONE_KEYS = (("next", "reward"), ("next", "done"), ("next", "terminated"), ("next", "truncated"))


def build_actor_qvalue(model: ModelConfig, env: EnvBase, adjacency: torch.Tensor):
    """A deterministic actor and a Q-value critic on ``model.state``."""
    check(model.init_plan is None, "model.init_plan", model.init_plan,
          "null for TD3/DDPG (a PPO setting; use model.init_limit)")  # fmt: skip
    check(BASE_KEY not in env.observation_spec.keys(True), "env.base.controller", "set",
          "null for TD3/DDPG (a residual around a base controller is a PPO setting)")  # fmt: skip
    in_key, encoder, features = state_input(model, env, adjacency)
    critic_hidden = model.critic_hidden if model.critic_hidden is not None else model.hidden
    return make_actor_qvalue(
        in_key,
        encoder,
        features,
        env.full_action_spec_unbatched["action"],
        model.hidden,
        critic_hidden,
        model.activation,
        model.squash,
        model.init_limit,
    )


@dataclass
class OffPolicy:
    """Loss, target updater, optimisers, replay buffer and exploration of one TD3/DDPG run."""

    loss: TD3Loss | DDPGLoss
    target: SoftUpdate
    actor_optimizer: torch.optim.Optimizer
    critic_optimizer: torch.optim.Optimizer
    buffer: TensorDictReplayBuffer
    noise: AdditiveGaussianModule
    policy: TensorDictSequential
    config: OffPolicyConfig
    in_key: str
    #: The critic's loss key: "loss_qvalue" (TD3) or "loss_value" (DDPG).
    critic_key: str
    actor_params: list
    critic_params: list
    steps: int = 0

    @classmethod
    def build(cls, actor, qvalue, action_spec, in_key: str, config: OffPolicyConfig) -> OffPolicy:
        span = float((action_spec.space.high - action_spec.space.low).max())
        if config.name == "td3":
            loss: TD3Loss | DDPGLoss = TD3Loss(
                actor,
                qvalue,
                action_spec=action_spec,
                num_qvalue_nets=2,
                policy_noise=config.policy_noise * span,
                noise_clip=config.noise_clip * span,
                loss_function="l2",
            )
            critic_params = list(loss.qvalue_network_params.flatten_keys().values())
            critic_key = "loss_qvalue"
        else:
            loss = DDPGLoss(actor, qvalue, loss_function="l2", delay_actor=True, delay_value=True)
            critic_params = list(loss.value_network_params.flatten_keys().values())
            critic_key = "loss_value"
        loss.make_value_estimator(gamma=config.gamma)
        target = SoftUpdate(loss, tau=config.tau)
        actor_params = list(loss.actor_network_params.flatten_keys().values())
        actor_optimizer = torch.optim.Adam(actor_params, lr=config.lr)
        critic_optimizer = torch.optim.Adam(critic_params, lr=config.critic_lr)
        buffer = TensorDictReplayBuffer(
            storage=LazyTensorStorage(config.buffer_size), batch_size=config.batch_size
        )
        noise = AdditiveGaussianModule(
            Composite(action=action_spec),
            sigma_init=config.exploration_sigma,
            sigma_end=config.exploration_sigma_end,
            annealing_num_steps=config.exploration_anneal_frames,
            std=span,
        )
        policy = TensorDictSequential(actor, noise)
        return cls(
            loss, target, actor_optimizer, critic_optimizer, buffer, noise, policy, config, in_key,
            critic_key, actor_params, critic_params,
        )  # fmt: skip

    def state_dict(self) -> dict:
        return {
            "loss": self.loss.state_dict(),
            "actor_optimizer": self.actor_optimizer.state_dict(),
            "critic_optimizer": self.critic_optimizer.state_dict(),
            "buffer": self.buffer.state_dict(),
            "noise": self.noise.state_dict(),
            "steps": self.steps,
        }

    def load_state_dict(self, state: dict) -> None:
        self.loss.load_state_dict(state["loss"])
        self.actor_optimizer.load_state_dict(state["actor_optimizer"])
        self.critic_optimizer.load_state_dict(state["critic_optimizer"])
        self.buffer.load_state_dict(state["buffer"])
        self.noise.load_state_dict(state["noise"])
        self.steps = state["steps"]

    def set_progress(self, iteration: int) -> None:
        c = self.config
        frac = 1.0 - iteration / c.iterations if c.anneal_lr else 1.0
        for optimizer, lr in ((self.actor_optimizer, c.lr), (self.critic_optimizer, c.critic_lr)):
            for group in optimizer.param_groups:
                group["lr"] = frac * lr

    def _transitions(self, batch: TensorDictBase) -> TensorDictBase:
        c = self.config
        keys = [self.in_key, "action", ("next", self.in_key), *DONE_KEYS]
        flat = batch.select(*keys).reshape(-1).clone()
        flat["next", "reward"] = (flat["next", "reward"] - c.reward_loc) / c.reward_scale
        return flat

    def update(self, batch: TensorDictBase, generator: torch.Generator | None = None) -> dict[str, float]:
        """Store one iteration's transitions, then run the gradient steps they pay for.

        Minibatches are drawn with torch's global generator, which the training loop seeds
        per iteration (``generator`` is unused: torchrl's sampler does not take one)."""
        c = self.config
        transitions = self._transitions(batch)
        self.buffer.extend(transitions)
        self.noise.step(transitions.numel())
        sums: dict[str, float] = {}
        count = actor_steps = 0
        if len(self.buffer) >= c.learning_starts:
            for _ in range(max(1, round(c.updates_per_step * transitions.numel()))):
                self.steps += 1
                move_actor = c.name == "ddpg" or self.steps % c.policy_delay == 0
                out = self.loss(self.buffer.sample())
                critic_loss = out[self.critic_key]
                self.critic_optimizer.zero_grad()
                self.actor_optimizer.zero_grad()
                total = critic_loss + out["loss_actor"] if move_actor else critic_loss
                total.backward()
                grads = {"grad_norm_critic": nn.utils.clip_grad_norm_(self.critic_params, c.max_grad_norm)}
                self.critic_optimizer.step()
                if move_actor:
                    grads["grad_norm_actor"] = nn.utils.clip_grad_norm_(self.actor_params, c.max_grad_norm)
                    self.actor_optimizer.step()
                    self.target.step()
                    actor_steps += 1
                    sums["loss_actor"] = sums.get("loss_actor", 0.0) + float(out["loss_actor"].detach())
                sums["loss_critic"] = sums.get("loss_critic", 0.0) + float(critic_loss.detach())
                for key, value in grads.items():
                    sums[key] = sums.get(key, 0.0) + float(value)
                count += 1
        stats = {
            "loss_critic": sums.get("loss_critic", 0.0) / max(count, 1),
            "loss_actor": sums.get("loss_actor", 0.0) / max(actor_steps, 1),
            "grad_norm_critic": sums.get("grad_norm_critic", 0.0) / max(count, 1),
            "grad_norm_actor": sums.get("grad_norm_actor", 0.0) / max(actor_steps, 1),
            "gradient_steps": float(count),
            "buffer_size": float(len(self.buffer)),
            "exploration_sigma": float(self.noise.sigma),
            "lr": self.actor_optimizer.param_groups[0]["lr"],
        }
        return stats
