"""Exploration that a batch can credit: pre-tanh noise held for an episode, or AR(1) in time.

PPO's default samples ``z = loc + scale·ε`` with a fresh ε every decision (``step``). Total
time responds to limits held for minutes, not to a 30-s jitter, so that noise carries almost
no credit signal (issue 20: R² = 0.0045 over 1280 transitions). :class:`CorrelatedExploration`
samples the same per-step distribution but correlates ε in time:

- ``episode``: one ε per episode and worker;
- ``ar1``: ``ε_t = ρ·ε_{t-1} + √(1-ρ²)·η_t`` (each ε_t is still standard normal);

and, with ``antithetic``, worker ``2k+1`` draws ``-ε`` of worker ``2k`` (both run the same
demand seed with ``env.paired_demand``), so the difference of their episodes is the
policy's response to ±ε. The marginal of every action is π's own ``TanhNormal(loc, scale)``,
so the stored ``loc``/``scale``/``action_log_prob`` and the PPO loss are unchanged.

A new episode is recognised per batch row by its ``time`` going back (or a new batch shape).
Noise is drawn from torch's global generator, which a run seeds per iteration.
"""

from __future__ import annotations

import math

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.envs.utils import ExplorationType, exploration_type, set_exploration_type
from torchrl.modules import ProbabilisticActor

from dvs_rg.core.errors import check


class CorrelatedExploration(TensorDictModuleBase):
    """Collect with ``actor``'s distribution and time-correlated pre-tanh noise.

    ``actor`` is the PPO :class:`~torchrl.modules.ProbabilisticActor` (its first module
    writes ``loc``/``scale``). Under a deterministic exploration type (evaluation) it is
    ``actor`` itself. The rows of a batch ``[workers]`` are the workers; ``antithetic``
    needs an even number of them.
    """

    def __init__(self, actor: ProbabilisticActor, mode: str, rho: float = 0.9, antithetic: bool = False) -> None:
        check(mode in ("episode", "ar1"), "algo.exploration", mode, "'episode' or 'ar1' (step is the actor itself)")
        check(0 <= rho < 1, "algo.exploration_rho", rho, "a correlation in [0, 1)")
        super().__init__()
        self.actor = actor
        self.mode = mode
        self.rho = float(rho)
        self.antithetic = antithetic
        self.in_keys = [*actor.in_keys, "time"]
        self.out_keys = list(actor.out_keys)
        self._noise: torch.Tensor | None = None
        self._time: torch.Tensor | None = None

    def _draw(self, shape: torch.Size) -> torch.Tensor:
        """Standard normal noise ``shape = [rows, act_dim]``, mirrored in row pairs if antithetic."""
        if not self.antithetic:
            return torch.randn(shape)
        rows = shape[0]
        check(rows % 2 == 0, "algo.antithetic", True, f"an even number of workers (this batch has {rows})")
        half = torch.randn(rows // 2, *shape[1:])
        return torch.stack([half, -half], 1).reshape(shape)

    def _step_noise(self, time: torch.Tensor, shape: torch.Size) -> torch.Tensor:
        flat = torch.Size([max(1, math.prod(shape[:-1])), shape[-1]])
        time = time.reshape(flat[0])
        fresh = self._draw(flat)
        if self._noise is None or self._noise.shape != flat:
            noise = fresh
        else:
            new_episode = (time <= self._time).unsqueeze(-1)
            if self.mode == "ar1":
                moved = self.rho * self._noise + math.sqrt(1 - self.rho**2) * fresh
            else:
                moved = self._noise
            noise = torch.where(new_episode, fresh, moved)
        self._noise, self._time = noise, time.clone()
        return noise.reshape(shape)

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        if exploration_type() in (ExplorationType.DETERMINISTIC, ExplorationType.MODE, ExplorationType.MEAN):
            return self.actor(tensordict)
        with torch.no_grad():
            tensordict = self.actor.module[0](tensordict)  # loc, scale
            dist = self.actor.build_dist_from_params(tensordict)
            loc, scale = tensordict.get("loc"), tensordict.get("scale")
            z = loc + scale * self._step_noise(tensordict.get("time"), loc.shape)
            action = z  # a Gaussian in m/s (model.squash=clip) is posted as drawn: the env clips
            if isinstance(dist, torch.distributions.TransformedDistribution):  # a TanhNormal
                for transform in dist.transforms:
                    action = transform(action)
                # stay strictly inside the bounds, as torchrl's sampled TanhNormal does
                low, high = dist.low, dist.high
                eps = torch.finfo(action.dtype).eps * (high - low)
                action = torch.minimum(torch.maximum(action, low + eps), high - eps)
            tensordict.set("action", action)
            tensordict.set("action_log_prob", dist.log_prob(action))
        return tensordict


class SampledPolicy(TensorDictModuleBase):
    """``actor`` as training collected with it: sampled, with ``mode`` noise (``step``: fresh
    each decision; ``episode``; ``ar1`` with ``rho``), whatever exploration type the caller
    sets, so that evaluation's runner can score what training optimised beside the mean.

    Each episode (``time`` going back) replays the same noise stream from ``seed``, drawn
    from its own generator state (the caller's global one is left as it was), so an episode
    is the same in any process and order.
    """

    def __init__(self, actor: ProbabilisticActor, mode: str, rho: float = 0.9, seed: int = 0) -> None:
        check(mode in ("step", "episode", "ar1"), "exploration", mode, "'step', 'episode' or 'ar1'")
        super().__init__()
        # step noise is AR(1) with ρ = 0: a fresh ε every decision
        self.explore = CorrelatedExploration(actor, "ar1" if mode == "step" else mode, 0.0 if mode == "step" else rho)
        self.seed = int(seed)
        self.in_keys = list(self.explore.in_keys)
        self.out_keys = list(self.explore.out_keys)
        self._rng: torch.Tensor | None = None
        self._time: torch.Tensor | None = None

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        time = tensordict.get("time").reshape(-1)
        if self._rng is None or self._time is None or self._time.shape != time.shape or bool((time <= self._time).any()):
            with torch.random.fork_rng(devices=[]):
                torch.manual_seed(self.seed)
                self._rng = torch.get_rng_state()
        self._time = time.clone()
        with torch.random.fork_rng(devices=[]), set_exploration_type(ExplorationType.RANDOM):
            torch.set_rng_state(self._rng)
            out = self.explore(tensordict)
            self._rng = torch.get_rng_state()
        return out
