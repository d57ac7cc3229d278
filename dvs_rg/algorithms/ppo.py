"""PPO for the merge: networks sized from the env's specs, GAE, minibatch epochs, λ rule."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import torch
from tensordict import TensorDictBase
from tensordict.nn import AddStateIndependentNormalScale
from torch import nn
from torchrl.envs import EnvBase
from torchrl.objectives.value import GAE

from dvs_rg.config.algo_configs import advantage_scaling
from dvs_rg.config.schemas import ModelConfig, PPOConfig
from dvs_rg.core.errors import ConfigError, check
from dvs_rg.envs.base_limits import BASE_KEY
from dvs_rg.models.deterministic import ACTIVATIONS
from dvs_rg.models.diagnostics import saturation
from dvs_rg.models.exploration import CorrelatedExploration
from dvs_rg.models.graph import GraphStateEncoder
from dvs_rg.models.heads import GraphMLP, WithBase, WithEpisodeTime, mlp
from dvs_rg.models.policy import make_actor_critic
from dvs_rg.objectives.ppo import AdaptiveKLClipPPOLoss, explained_variance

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


def build_actor_critic(
    model: ModelConfig, env: EnvBase, adjacency: torch.Tensor, window: tuple[float, float] | None = None
):
    """Actor and critic for ``env``; ``model.state`` picks the graph, flat or density state,
    ``model.state_independent_scale`` a learnt log-std per lane, ``model.critic_time`` a
    critic that also reads the episode's time within ``window`` (begin, end in s)."""
    check(not model.critic_time or window is not None, "model.critic_time", True,
          "false, or a window (begin, end) of the episode for the critic's time input")  # fmt: skip
    action_spec = env.full_action_spec_unbatched["action"]
    act_dim = action_spec.shape[-1]
    outputs = act_dim if model.state_independent_scale else 2 * act_dim
    activation = ACTIVATIONS[model.activation]
    critic_hidden = model.critic_hidden if model.critic_hidden is not None else model.hidden
    in_key, encoder, features = state_input(model, env, adjacency)
    base_key = BASE_KEY if BASE_KEY in env.observation_spec.keys(True) else None
    check(not model.actor_base or base_key is not None, "model.actor_base", True,
          "false without a base controller (env.base.controller): there are no base limits to read")  # fmt: skip
    low, high = action_spec.space.low, action_spec.space.high
    if encoder is not None:
        actor_encoder = encoder()
        critic_encoder = actor_encoder if model.share_encoder else encoder()
        if model.actor_base:
            head = mlp(actor_encoder.flat_features + act_dim, outputs, model.hidden, activation)
            actor_net: nn.Module = WithBase(head, low, high, actor_encoder)
        else:
            actor_net = GraphMLP(actor_encoder, model.hidden, outputs, activation)
        if model.critic_time:
            head = mlp(critic_encoder.flat_features + 1, 1, critic_hidden, activation)
            critic_net: nn.Module = _with_time(head, window, critic_encoder)
        else:
            critic_net = GraphMLP(critic_encoder, critic_hidden, 1, activation)
    else:
        actor_net = mlp(features + act_dim * model.actor_base, outputs, model.hidden, activation)
        if model.actor_base:
            actor_net = WithBase(actor_net, low, high)
        if model.critic_time:
            critic_net = _with_time(mlp(features + 1, 1, critic_hidden, activation), window)
        else:
            critic_net = mlp(features, 1, critic_hidden, activation)
    start = list(model.init_plan) if model.init_plan is not None else model.init_limit
    if base_key is not None:  # the residual starts at zero: the policy is the base controller
        check(start is None, "model.init_plan" if model.init_plan is not None else "model.init_limit", start,
              "null with a base controller (env.base): the policy starts as the controller")  # fmt: skip
    _init_mean(actor_net, action_spec, start, scale_rows=not model.state_independent_scale,
               squash=model.squash, residual=base_key is not None)  # fmt: skip
    return make_actor_critic(
        actor_net, critic_net, in_key, action_spec, scale_mapping=f"biased_softplus_{model.init_std}",
        state_independent_scale=model.state_independent_scale, init_scale=model.init_std,
        critic_keys=("time",) if model.critic_time else (), squash=model.squash, base_key=base_key,
        actor_keys=(base_key,) if model.actor_base else (),
    )  # fmt: skip


def _with_time(head: nn.Module, window, encoder: nn.Module | None = None) -> WithEpisodeTime:
    begin, end = window
    return WithEpisodeTime(head, begin, end - begin, encoder)


def _init_mean(actor_net: nn.Module, action_spec, init_limit: float | list[float] | None,
               scale_rows: bool = True, squash: str = "tanh", residual: bool = False) -> None:  # fmt: skip
    """Start the policy's mean at ``init_limit`` (one speed for every lane, or one per lane:
    ``model.init_plan``), nearly independent of the state (``squash``: through tanh, or
    linear in half ranges for "clip", where the box's edges are allowed); with ``scale_rows``
    the scale rows of the last layer shrink alike, so the start's std is ``init_std`` on every
    state and Adam's first steps do not go to the scale. ``residual`` (``init_limit`` None):
    the mean's rows start at zero, so that a residual around a base controller is zero on
    every state and the start posts the controller's limits to the bit."""
    act_dim = action_spec.shape[-1]
    last = [m for m in actor_net.modules() if isinstance(m, nn.Linear)][-1]
    if residual:
        unit = torch.zeros(act_dim)
    elif init_limit is None:
        return
    else:
        unit = _unit(action_spec, init_limit)
    with torch.no_grad():
        last.weight[:act_dim].mul_(0.0 if residual else 0.01)
        last.bias[:act_dim].copy_(unit if squash == "clip" else torch.atanh(unit))
        if scale_rows and last.out_features > act_dim:
            last.weight[act_dim:].mul_(0.01)
            last.bias[act_dim:].zero_()  # biased_softplus_{init_std}(0) = init_std


def _unit(action_spec, init_limit: float | list[float]) -> torch.Tensor:
    """``init_limit`` (checked) in half ranges of the action range, in [-1, 1]."""
    act_dim = action_spec.shape[-1]
    low, high = float(action_spec.space.low.min()), float(action_spec.space.high.max())
    if isinstance(init_limit, list):
        name, limits = "model.init_plan", init_limit
        check(len(limits) == act_dim, name, limits, f"one speed per lane ({act_dim} lanes)")
        inside = all(low - 1e-4 <= v <= high + 1e-4 for v in limits)  # float32 bounds
        check(inside, name, limits, f"speeds in [{low:.2f}, {high:.2f}] m/s")
    else:
        name, limits = "model.init_limit", [init_limit] * act_dim
        check(low < init_limit < high, name, init_limit, f"a speed inside ({low}, {high}) m/s")
    return 2 * (torch.tensor(limits, dtype=torch.float32) - low) / (high - low) - 1


@dataclass
class PPO:
    """Loss, advantage estimator and optimiser of one PPO run."""

    loss: AdaptiveKLClipPPOLoss
    advantage: GAE
    optimizer: torch.optim.Optimizer
    config: PPOConfig
    actor: nn.Module
    #: The collecting policy: ``actor``, or it with time-correlated noise (algo.exploration).
    collector_policy: nn.Module | None = None
    #: Running mean of the squared paired advantage (algo.advantage=paired); 0: none yet.
    paired_scale_sq: float = 0.0

    @classmethod
    def build(cls, actor, critic, config: PPOConfig) -> PPO:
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
            normalize_advantage=advantage_scaling(config) == "minibatch",
        )
        advantage = GAE(gamma=config.gamma, lmbda=config.gae_lambda, value_network=critic, average_gae=False)
        critic_params = list(critic.parameters())
        shared = {id(p) for p in critic_params}
        actor_params = [p for p in actor.parameters() if id(p) not in shared]
        optimizer = torch.optim.Adam(  # foreach: the same steps to the bit, in fewer dispatches
            [{"params": actor_params, "lr": config.lr}, {"params": critic_params, "lr": config.critic_lr}],
            foreach=True,
        )
        policy = actor
        if config.exploration != "step":
            policy = CorrelatedExploration(actor, config.exploration, config.exploration_rho, config.antithetic)
        if config.sigma_schedule is not None:
            scale_parameter(actor).requires_grad_(False)  # set by set_progress, not by Adam
        return cls(loss, advantage, optimizer, config, actor, policy)

    def epochs(
        self, flat: TensorDictBase, generator: torch.Generator, after_step: Callable[[], None] | None = None
    ) -> dict[str, float]:
        """The minibatch epochs on a flat batch that holds its advantages.

        Each minibatch takes one step of actor and critic together, until the first
        minibatch whose KL(π_old‖π) passes ``kl_stop`` × ``kl_target``: from that one on the
        actor stops and the critic alone steps through the remaining epochs. Returns the
        actor steps' mean losses, ``grad_norm``/``grad_norm_critic`` (each group's norm
        before its clip), ``gradient_steps`` (the actor's), ``critic_steps`` and
        ``kl_stopped``. ``after_step`` runs after each actor step
        (benchmarks/ppo_trust_region.py)."""
        c = self.config
        actor_group, critic_group = self.optimizer.param_groups
        sums: dict[str, float] = {}
        actor_steps = critic_steps = 0
        actor_on = True
        for _ in range(c.epochs):
            order = torch.randperm(flat.shape[0], generator=generator)
            for start in range(0, flat.shape[0], c.minibatch_size):
                minibatch = flat[order[start : start + c.minibatch_size]]
                out = self.loss(minibatch) if actor_on else None
                if out is not None and self._outside_trust_region(out):
                    actor_on, out = False, None  # the actor stops at this minibatch
                critic_steps += 1
                if out is None:
                    self._step(self.loss.critic_loss(minibatch), [critic_group])
                    continue
                actor_norm, critic_norm = self._step(
                    out["loss_objective"] + out["loss_critic"] + out["loss_entropy"], [actor_group, critic_group]
                )
                values = {key: float(value.detach()) for key, value in out.items()}
                for key, value in {**values, "grad_norm": actor_norm, "grad_norm_critic": critic_norm}.items():
                    sums[key] = sums.get(key, 0.0) + value
                actor_steps += 1
                if after_step is not None:
                    after_step()
        return {**_means(sums, actor_steps), "critic_steps": float(critic_steps), "kl_stopped": float(not actor_on)}

    def _outside_trust_region(self, out: TensorDictBase) -> bool:
        """Whether a minibatch's loss output shows a KL past ``kl_stop`` × ``kl_target``."""
        c = self.config
        return c.kl_stop is not None and float(out.get("kl", out["kl_approx"])) > c.kl_stop * c.kl_target

    def _step(self, total: torch.Tensor, groups: list[dict]) -> list[float]:
        """One optimiser step on ``total``; each parameter group's gradient clipped apart (the
        critic's large early gradients must not shrink the policy's step). Returns the norms."""
        self.optimizer.zero_grad()
        total.backward()
        norms = [float(nn.utils.clip_grad_norm_(group["params"], self.config.max_grad_norm, foreach=True))
                 for group in groups]  # fmt: skip
        self.optimizer.step()
        return norms

    @property
    def policy(self):
        """The collecting policy (samples from π; with time-correlated noise if configured)."""
        return self.collector_policy if self.collector_policy is not None else self.actor

    def state_dict(self) -> dict:
        return {
            "loss": self.loss.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "paired_scale_sq": self.paired_scale_sq,
        }

    def load_state_dict(self, state: dict) -> None:
        self.loss.load_state_dict(state["loss"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.paired_scale_sq = float(state.get("paired_scale_sq", 0.0))

    def set_progress(self, iteration: int) -> None:
        """Learning rates for ``iteration`` (0-based): linear decay to 0 with ``anneal_lr``;
        the policy's std on ``sigma_schedule``'s line, from its start to its end at the last."""
        c = self.config
        frac = 1.0 - iteration / c.iterations if c.anneal_lr else 1.0
        for group, lr in zip(self.optimizer.param_groups, (c.lr, c.critic_lr), strict=True):
            group["lr"] = frac * lr
        if c.sigma_schedule is not None:
            start, end = c.sigma_schedule
            sigma = start + (end - start) * iteration / max(1, c.iterations - 1)
            with torch.no_grad():
                scale_parameter(self.actor).fill_(math.log(sigma))

    def _explained_variance(self, flat: TensorDictBase) -> float:
        with torch.no_grad():
            value = self.loss.critic_network(flat.copy()).get("state_value")
        return float(explained_variance(value, flat["value_target"]))

    def prepare(self, batch: TensorDictBase) -> tuple[TensorDictBase, dict[str, float]]:
        """A copy of an iteration's batch ``[workers, time]`` with its value targets and
        advantages (GAE, or paired), flattened for the minibatches; and what it logs."""
        c = self.config
        batch = batch.clone()
        batch["next", "reward"] = (batch["next", "reward"] - c.reward_loc) / c.reward_scale
        with torch.no_grad():
            self.advantage(batch)  # value targets for the critic (and GAE's advantage)
        extra: dict[str, float] = {}
        scaling = advantage_scaling(c)  # "minibatch": in the loss
        if scaling == "paired":
            raw = paired_advantage(batch["next", "reward"], batch["next", "done"], batch["demand_seed"], c.gamma)
            second = float(raw.pow(2).mean())
            self.paired_scale_sq = second if self.paired_scale_sq == 0 else 0.9 * self.paired_scale_sq + 0.1 * second
            batch["advantage"] = raw / (math.sqrt(self.paired_scale_sq) + 1e-8)
            extra["paired_advantage_std"] = math.sqrt(self.paired_scale_sq)
        elif scaling == "seed":
            batch["advantage"] = normalize_per_seed(batch["advantage"], batch["demand_seed"])
        return batch.reshape(-1), extra

    def update(self, batch: TensorDictBase, generator: torch.Generator) -> dict[str, float]:
        """Minibatch epochs on one iteration's batch; λ adapts once from the final KL. The
        actor's epochs stop early once a minibatch's KL passes ``kl_stop`` × ``kl_target``."""
        c = self.config
        flat, extra = self.prepare(batch)
        # the loss's keys only: a minibatch of every collected key ("next", the metrics)
        # costs more to index than its step (0.6 ms of 1.4)
        flat = flat.select(*self.loss.in_keys, *self.actor.dist_params_keys, strict=False)
        before = self._explained_variance(flat)
        stats = self.epochs(flat, generator)
        with torch.no_grad():
            final = self.loss(flat)  # KL of the updated policy against the collecting one
        stats["kl_iteration"] = float(final.get("kl", final["kl_approx"]))
        stopped = bool(stats["kl_stopped"])
        stats["kl_coef"] = self.loss.update_kl_coef(stats["kl_iteration"], stopped) if c.use_kl else 0.0
        stats["lr"] = self.optimizer.param_groups[0]["lr"]
        stats["explained_variance_before"] = before
        stats["explained_variance_after"] = float(final["explained_variance"])
        stats["scale_mean"] = float(flat["scale"].mean())
        for lane, value in enumerate(flat["scale"].reshape(-1, flat["scale"].shape[-1]).mean(0)):
            stats[f"scale_lane{lane}"] = float(value)
        stats.update(saturation(self.actor.module[0], flat))  # loc, scale: no sample drawn
        return {**stats, **extra}


def scale_parameter(actor: nn.Module) -> nn.Parameter:
    """The log-std parameter of an actor with a state-independent scale (algo.sigma_schedule)."""
    for module in actor.modules():
        if isinstance(module, AddStateIndependentNormalScale):
            return module.state_independent_scale
    raise ConfigError(
        "algo.sigma_schedule is set but the actor's std depends on the state: "
        "set model.state_independent_scale=true (one std per lane) or algo.sigma_schedule=null"
    )


def paired_advantage(
    reward: torch.Tensor, done: torch.Tensor, demand_seed: torch.Tensor, gamma: float
) -> torch.Tensor:
    """The discounted return-to-go of each step minus its partner's: workers ``2k`` and
    ``2k+1`` of a batch ``[workers, time, 1]`` ran the same demand seed, so the difference of
    their returns from step t on is what their actions (±noise) made of it. The return resets
    at each ``done`` (several episodes an iteration)."""
    workers = reward.shape[0]
    check(reward.ndim == 3 and workers % 2 == 0, "algo.advantage=paired batch", tuple(reward.shape),
          "[workers, time, 1] with an even number of workers")  # fmt: skip
    seeds = demand_seed.expand_as(reward)
    if not torch.equal(seeds[0::2], seeds[1::2]):
        raise ValueError(
            "algo.advantage=paired: workers 2k and 2k+1 ran different demand seeds "
            f"({seeds[0::2, 0, 0].tolist()} vs {seeds[1::2, 0, 0].tolist()}); set env.paired_demand=true"
        )
    ret = torch.zeros_like(reward)
    running = torch.zeros_like(reward[:, 0])
    for t in range(reward.shape[1] - 1, -1, -1):
        running = reward[:, t] + gamma * running * (~done[:, t]).to(reward.dtype)
        ret[:, t] = running
    diff = ret[0::2] - ret[1::2]
    out = torch.empty_like(ret)
    out[0::2], out[1::2] = diff, -diff
    return out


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
