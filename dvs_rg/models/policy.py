"""Actor/critic builder: a bounded Gaussian policy on the speed-limit range and a state-value critic.

Two action paths (``model.squash``):

- ``tanh`` (the paper's): a :class:`~torchrl.modules.TanhNormal` squashed onto
  ``[v_min, v_max]``. Near the ends of tanh a unit of noise moves a limit by a few cm/s, so
  a mean that drifts there cannot feel its gradient (issue 35: lanes at pre-tanh -2.5 to -3.4);
- ``clip``: a Gaussian in m/s, its mean ``center + half·u`` and std ``half·σ`` in half
  ranges of the limits, sampled unbounded and clipped to ``[v_min, v_max]`` by the env (which
  counts the clipped limits), as Stable-Baselines3 does for Box actions. Its gradient is the
  same everywhere; evaluation posts ``clip(loc)``.

With ``base_key`` (``clip`` only) the mean is ``base + half·u``: a residual around the limits
that a base controller writes into the observation (:mod:`dvs_rg.envs.base_limits`).
"""

from __future__ import annotations

import math

import torch
from tensordict.nn import (
    AddStateIndependentNormalScale,
    InteractionType,
    NormalParamExtractor,
    TensorDictModule,
    TensorDictSequential,
)
from torch import nn
from torchrl.data import Bounded
from torchrl.modules import IndependentNormal, ProbabilisticActor, TanhNormal, ValueOperator

from dvs_rg.core.errors import check

#: Keys the actor writes beside ``"action"``: the pre-tanh Normal parameters, kept in the batch
#: so that the loss can compute KL(π_old ‖ π) analytically.
DIST_KEYS = ("loc", "scale")
#: PPO's action paths (``model.squash``; see the module docstring).
PPO_SQUASHES = ("tanh", "clip")


class InLimits(nn.Module):
    """``(u, σ)`` in half ranges of ``[low, high]`` → ``(center + span·u, span·σ)`` in m/s
    (``span``: the half range)."""

    def __init__(self, low: torch.Tensor, high: torch.Tensor) -> None:
        super().__init__()
        self.register_buffer("center", (torch.as_tensor(high) + torch.as_tensor(low)) / 2)
        self.register_buffer("span", (torch.as_tensor(high) - torch.as_tensor(low)) / 2)

    def forward(self, params: tuple[torch.Tensor, ...]) -> tuple[torch.Tensor, ...]:
        loc, scale, *others = params
        return (self.center + self.span * loc, self.span * scale, *others)


class AroundBase(nn.Module):
    """``(u, σ, base)`` in half ranges of ``[low, high]`` → ``(base + span·u, span·σ)`` in m/s."""

    def __init__(self, low: torch.Tensor, high: torch.Tensor) -> None:
        super().__init__()
        self.register_buffer("span", (torch.as_tensor(high) - torch.as_tensor(low)) / 2)

    def forward(self, loc: torch.Tensor, scale: torch.Tensor, base: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return base.to(loc.dtype) + self.span * loc, self.span * scale


class _Chain(nn.Sequential):
    """``nn.Sequential`` whose first module takes several inputs (the same state-dict keys)."""

    def forward(self, *inputs: torch.Tensor):
        first, *rest = self
        out = first(*inputs)
        for module in rest:
            out = module(out)
        return out


def make_actor_critic(
    backbone_actor: nn.Module,
    backbone_critic: nn.Module,
    in_key: str,
    action_spec: Bounded,
    *,
    state_independent_scale: bool = False,
    scale_mapping: str = "biased_softplus_1.0",
    scale_lb: float = 1e-4,
    init_scale: float = 1.0,
    critic_keys: tuple[str, ...] = (),
    squash: str = "tanh",
    base_key: str | None = None,
    actor_keys: tuple[str, ...] = (),
) -> tuple[ProbabilisticActor, ValueOperator]:
    """Build the PPO policy and critic on ``in_key`` (``"lane_nodes"`` [.., N, F] or ``"observation"`` [.., 44]).

    The actor maps ``in_key`` to ``loc``/``scale`` of a Normal over the pre-tanh action, squashed
    by :class:`~torchrl.modules.TanhNormal` (``tanh_loc=False``, so ``loc`` is the Normal's mean)
    onto ``[action_spec.low, action_spec.high]``. It samples by default (``InteractionType.RANDOM``)
    and writes ``action``, ``action_log_prob``, ``loc`` and ``scale``.

    ``backbone_actor`` must output ``2 * action_dim`` features (split into loc and the raw scale,
    mapped by ``scale_mapping``), or ``action_dim`` with ``state_independent_scale`` (one learnt
    scale per action dimension, mapped by ``exp``, starting at ``init_scale``). ``backbone_critic``
    reads ``in_key`` and then ``critic_keys`` and must output one feature, written as ``state_value``;
    ``backbone_actor`` reads ``in_key`` and then ``actor_keys`` (e.g. the base's limits).
    ``squash="clip"``: a Gaussian in m/s instead (:class:`InLimits`; the module docstring);
    with ``base_key``, around the observation's base limits (:class:`AroundBase`).
    """
    check(squash in PPO_SQUASHES, "model.squash", squash, f"one of {PPO_SQUASHES} for PPO")
    check(base_key is None or squash == "clip", "model.squash", squash,
          "'clip' with a base controller (env.base): the residual is in m/s")  # fmt: skip
    check(
        isinstance(action_spec, Bounded), "action_spec", type(action_spec).__name__, "a torchrl Bounded spec"
    )
    check(len(action_spec.shape) == 1, "action_spec.shape", tuple(action_spec.shape), "1-D (action_dim,)")
    if state_independent_scale:
        params = (_Chain if actor_keys else nn.Sequential)(
            backbone_actor, AddStateIndependentNormalScale(
                action_spec.shape[-1], scale_lb=scale_lb, init_value=math.log(init_scale)
            ),
        )
    else:
        params = (_Chain if actor_keys else nn.Sequential)(
            backbone_actor, NormalParamExtractor(scale_mapping, scale_lb=scale_lb)
        )
    low, high = action_spec.space.low, action_spec.space.high
    if base_key is not None:
        residual = ["residual_loc", "residual_scale"]
        module = TensorDictSequential(
            TensorDictModule(params, in_keys=[in_key, *actor_keys], out_keys=residual),
            TensorDictModule(AroundBase(low, high), in_keys=[*residual, base_key], out_keys=list(DIST_KEYS)),
        )
    else:
        if squash == "clip":
            params.append(InLimits(low, high))
        module = TensorDictModule(params, in_keys=[in_key, *actor_keys], out_keys=list(DIST_KEYS))
    if squash == "clip":
        distribution, kwargs = IndependentNormal, {}
    else:
        distribution = TanhNormal
        kwargs = {"low": low, "high": high, "tanh_loc": False}
    actor = ProbabilisticActor(
        module,
        in_keys=list(DIST_KEYS),
        spec=action_spec,
        distribution_class=distribution,
        distribution_kwargs=kwargs,
        return_log_prob=True,
        default_interaction_type=InteractionType.RANDOM,
    )
    critic = ValueOperator(backbone_critic, in_keys=[in_key, *critic_keys], out_keys=["state_value"])
    return actor, critic
