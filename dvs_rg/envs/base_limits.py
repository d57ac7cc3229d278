"""A base controller's limits in the observation, for a learner that posts a residual around them.

:class:`BaseLimits` runs a controller that does not learn (a switch, a rule, MTFC: anything
of the controller registry) on every observation and writes what it would post as
``base_action`` ``[..., controlled lanes]``. A PPO actor built on such an environment posts
``base_action + residual`` (:mod:`dvs_rg.models.policy`), its residual zero at the start, so
that the untrained policy *is* the controller and learning starts from its closed loop
(issue 35). The controller keeps its own state (a switch's on/off and hold, MTFC's
integral) across the episode, and it sees each observation once, in order, exactly as it
would as a policy; a new episode is recognised by its ``time`` going back, as the
controllers themselves do. ``base_action`` is part of the observation, so a batch stores it
and the loss recomputes the policy's distribution from the base that was posted.
"""

from __future__ import annotations

from collections.abc import Callable

import torch
from tensordict import TensorDictBase
from torchrl.data import Bounded, Composite
from torchrl.envs.transforms import Transform

#: The observation key of the base controller's limits.
BASE_KEY = "base_action"


class BaseLimits(Transform):
    """Writes ``controller``'s limits for each observation as :data:`BASE_KEY`.

    ``controller(td)`` is a policy over a TensorDict of lane readings that writes
    ``"action"`` (``dvs_rg.config.controllers.ControllerSpec.builder``'s product); it runs
    on a shallow copy, so the observation keeps no ``action`` of its own. ``low``/``high``:
    the action range, the spec of the written limits.
    """

    def __init__(self, controller: Callable[[TensorDictBase], TensorDictBase], low: torch.Tensor,
                 high: torch.Tensor) -> None:  # fmt: skip
        super().__init__(in_keys=[], out_keys=[BASE_KEY])
        self.controller = controller
        self.register_buffer("low", torch.as_tensor(low, dtype=torch.float32))
        self.register_buffer("high", torch.as_tensor(high, dtype=torch.float32))

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        limits = self.controller(next_tensordict.copy()).get("action")
        limits = torch.minimum(torch.maximum(limits.to(torch.float32), self.low), self.high)
        next_tensordict.set(BASE_KEY, limits.expand(*next_tensordict.batch_size, self.low.shape[-1]).clone())
        return next_tensordict

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict_reset)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        batch = observation_spec.shape
        observation_spec[BASE_KEY] = Bounded(
            self.low.expand(*batch, *self.low.shape).clone(), self.high.expand(*batch, *self.high.shape).clone(),
            shape=(*batch, *self.low.shape), dtype=torch.float32, device=observation_spec.device,
        )  # fmt: skip
        return observation_spec
