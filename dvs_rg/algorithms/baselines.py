"""Controllers that do not learn: no control (every controlled lane at v_max)."""

from __future__ import annotations

from tensordict import TensorDictBase
from torchrl.envs import EnvBase


def no_control_policy(env: EnvBase):
    """No-VSL: every controlled lane at the top of the action range (v_max)."""
    high = env.full_action_spec_unbatched["action"].space.high

    def policy(td: TensorDictBase) -> TensorDictBase:  # torchrl matches the name "td"
        td["action"] = high.clone()
        return td

    return policy
