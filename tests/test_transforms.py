"""Action and reward transforms of the baselines, and the density state, on hand-made inputs."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict

from dvs_rg.core.errors import ConfigError
from dvs_rg.envs.transforms import HybridReward, LaneDensity, QuantizeLimits

MPH5 = 2.2352


def test_limits_are_posted_in_5_mph_steps_inside_the_range():
    q = QuantizeLimits(12.88, 30.76, MPH5)
    action = torch.tensor([12.88, 13.9, 14.1, 29.9, 30.76, 35.0, 0.0])
    posted = q._inv_apply_transform(action)
    want = [12.88, 12.88, 12.88 + MPH5, 30.76, 30.76, 30.76, 12.88]  # 8 steps = 30.7616: clamped
    assert posted.tolist() == pytest.approx(want, abs=1e-4)
    steps = (posted - 12.88) / MPH5
    assert torch.allclose(steps, steps.round(), atol=1e-3)


def test_a_step_larger_than_the_range_is_refused():
    with pytest.raises(ConfigError, match="env.action_step=20"):
        QuantizeLimits(12.88, 30.76, 20)


def test_hybrid_reward_weighs_efficiency_against_ttc_risk():
    td = TensorDict(
        {"v_ma": torch.tensor([0.8]), "npc_share": torch.tensor([0.9]), "reward": torch.tensor([0.0])}, []
    )
    out = HybridReward(0.5, 0.5)._call(td)
    assert out["reward"].item() == pytest.approx(0.5 * 0.8 - 0.5 * 0.1)
    td["npc_share"] = torch.tensor([1.0])  # no vehicle under the TTC threshold: no risk
    assert HybridReward(1.0, 3.0)._call(td)["reward"].item() == pytest.approx(0.8)
    with pytest.raises(ConfigError, match="weights"):
        HybridReward(0.0, 0.0)


def test_density_state_is_the_occupancy_share_of_jam_density():
    td = TensorDict({"lane_occupancy": torch.tensor([0.0, 0.25, 1.0])}, [])
    assert LaneDensity()._call(td)["density"].tolist() == [0.0, 0.25, 1.0]
