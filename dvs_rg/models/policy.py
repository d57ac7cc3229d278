"""Actor/critic builder: a TanhNormal policy bounded to the speed-limit range and a state-value critic."""

from __future__ import annotations

import math

from tensordict.nn import (
    AddStateIndependentNormalScale,
    InteractionType,
    NormalParamExtractor,
    TensorDictModule,
)
from torch import nn
from torchrl.data import Bounded
from torchrl.modules import ProbabilisticActor, TanhNormal, ValueOperator

from dvs_rg.errors import check

#: Keys the actor writes beside ``"action"``: the pre-tanh Normal parameters, kept in the batch
#: so that the loss can compute KL(π_old ‖ π) analytically.
DIST_KEYS = ("loc", "scale")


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
) -> tuple[ProbabilisticActor, ValueOperator]:
    """Build the PPO policy and critic on ``in_key`` (``"lane_nodes"`` [.., N, F] or ``"observation"`` [.., 44]).

    The actor maps ``in_key`` to ``loc``/``scale`` of a Normal over the pre-tanh action, squashed
    by :class:`~torchrl.modules.TanhNormal` (``tanh_loc=False``, so ``loc`` is the Normal's mean)
    onto ``[action_spec.low, action_spec.high]``. It samples by default (``InteractionType.RANDOM``)
    and writes ``action``, ``action_log_prob``, ``loc`` and ``scale``.

    ``backbone_actor`` must output ``2 * action_dim`` features (split into loc and the raw scale,
    mapped by ``scale_mapping``), or ``action_dim`` with ``state_independent_scale`` (one learnt
    scale per action dimension, mapped by ``exp``, starting at ``init_scale``). ``backbone_critic``
    reads ``in_key`` and then ``critic_keys`` and must output one feature, written as ``state_value``.
    """
    check(
        isinstance(action_spec, Bounded), "action_spec", type(action_spec).__name__, "a torchrl Bounded spec"
    )
    check(len(action_spec.shape) == 1, "action_spec.shape", tuple(action_spec.shape), "1-D (action_dim,)")
    if state_independent_scale:
        params = nn.Sequential(
            backbone_actor, AddStateIndependentNormalScale(
                action_spec.shape[-1], scale_lb=scale_lb, init_value=math.log(init_scale)
            ),
        )
    else:
        params = nn.Sequential(backbone_actor, NormalParamExtractor(scale_mapping, scale_lb=scale_lb))
    actor = ProbabilisticActor(
        TensorDictModule(params, in_keys=[in_key], out_keys=list(DIST_KEYS)),
        in_keys=list(DIST_KEYS),
        spec=action_spec,
        distribution_class=TanhNormal,
        distribution_kwargs={"low": action_spec.space.low, "high": action_spec.space.high, "tanh_loc": False},
        return_log_prob=True,
        default_interaction_type=InteractionType.RANDOM,
    )
    critic = ValueOperator(backbone_critic, in_keys=[in_key, *critic_keys], out_keys=["state_value"])
    return actor, critic
