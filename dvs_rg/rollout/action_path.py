"""A learned policy's deterministic action path, the same on every CPU.

A trained actor's float32 forward pass differs in its last bits between CPUs: PyTorch and MKL
pick their kernels by the instruction set (AVX2, AVX-512, ...) and the number of threads.
SUMO amplifies a difference of one float32 ulp in a posted limit (2e-6 m/s) into another
episode within minutes: on the paper's merge, DVS-RG seed 1 on demand seed 20007 scored
143.91 veh·h with AVX2 kernels and 151.46 with the portable ones
(``ATEN_CPU_CAPABILITY=default MKL_ENABLE_INSTRUCTIONS=SSE4_2``), from the same weights.

:class:`ExactActor` therefore runs the actor in float64, where those differences are about
1e-15, and posts its limits on a grid of :data:`LIMIT_RESOLUTION` m/s, so that a difference
of the CPU almost never (about 1e-13 an action) moves a limit to another grid point.
Evaluation, validation and replay run every learned policy through it; :data:`ACTION_PATH`
names this path in the episode journals' keys and in every evaluation record, so that rows
made under another path are neither reused nor compared (:mod:`dvs_rg.rollout.journal`).
"""

from __future__ import annotations

import copy

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import nn

#: The grid of the posted limits of a learned policy (m/s): 0.036 km/h.
LIMIT_RESOLUTION = 0.01
#: The version of the action path of learned policies. Change it with any change of what a
#: trained actor's weights post to SUMO (precision, grid, squash, quantisation, shared limit,
#: limit steps): journals and records made under another version are then refused.
ACTION_PATH = "float64-grid0.01-v1"


class ExactActor(TensorDictModuleBase):
    """``actor`` (a deterministic TensorDict actor) in float64, its ``action`` rounded to
    ``resolution`` m/s and kept in ``[low, high]``; every output written back as float32."""

    def __init__(self, actor: nn.Module, low: torch.Tensor, high: torch.Tensor,
                 resolution: float = LIMIT_RESOLUTION) -> None:  # fmt: skip
        super().__init__()
        if not resolution > 0:
            raise ValueError(f"resolution={resolution!r}: expected a grid step > 0 (m/s)")
        self.actor = copy.deepcopy(actor).double()
        self.in_keys = list(actor.in_keys)
        self.out_keys = list(actor.out_keys)
        self.register_buffer("low", torch.as_tensor(low, dtype=torch.float64))
        self.register_buffer("high", torch.as_tensor(high, dtype=torch.float64))
        self.resolution = resolution

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        inputs = tensordict.select(*self.in_keys).apply(
            lambda x: x.double() if x.is_floating_point() else x
        )
        out = self.actor(inputs)
        action = torch.round(out.get("action") / self.resolution) * self.resolution
        out.set("action", torch.minimum(torch.maximum(action, self.low), self.high))
        for key in self.out_keys:
            value = out.get(key)
            tensordict.set(key, value.float() if value.is_floating_point() else value)
        return tensordict


def learned(policy) -> bool:
    """Whether ``policy`` is a trained module (it has weights), not a controller or None."""
    return isinstance(policy, nn.Module) and any(True for _ in policy.parameters())


def exact_actor(policy: nn.Module, env) -> nn.Module:
    """``policy`` on :class:`ExactActor`'s path, within ``env``'s action bounds; a module
    without weights (a controller behind the learner's surface) as it is."""
    if isinstance(policy, ExactActor) or not learned(policy):
        return policy
    space = env.full_action_spec_unbatched["action"].space
    return ExactActor(policy, space.low, space.high)
