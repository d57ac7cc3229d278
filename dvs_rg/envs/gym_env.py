"""The merge as a Gymnasium environment, ``dvs_rg/Merge-v0``, for any RL library.

Same simulation, seeds, action checks and features as the TorchRL :class:`MergeEnv`.
Observation: ``Box(44,)`` (occupancy, speed / road limit per state lane); action:
``Box(5,)`` of speed limits in m/s. The final step's ``info`` holds the episode's
``tst``, ``awt``, ``bt``, ``npc`` and ``delay`` (and backlog, teleports, clipped actions).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from dvs_rg.envs.episodes import DemandSchedule, clip_limits
from dvs_rg.envs.features import lane_node_features
from dvs_rg.sim.config import SimConfig, sim_config
from dvs_rg.sim.session import Readings, SumoSession

ENV_ID = "dvs_rg/Merge-v0"


class MergeGymEnv(gym.Env):
    """Gymnasium front end of the merge; one step is one control interval."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        config: SimConfig | None = None,
        demand_seeds: Sequence[int] | None = None,
        demand_pool: int = 16,
        **overrides: Any,
    ) -> None:
        self.config = config or sim_config(**overrides)
        self.session = SumoSession(self.config)
        self.layout = self.session.layout
        self.schedule = DemandSchedule(demand_seeds, demand_pool)
        lanes = self.layout.num_lanes
        self.observation_space = gym.spaces.Box(0.0, 2.0, shape=(2 * lanes,), dtype=np.float32)
        self.action_space = gym.spaces.Box(
            self.config.v_min,
            self.config.v_max,
            shape=(len(self.session.controlled_lanes),),
            dtype=np.float32,
        )
        self._clipped = 0

    def _features(self, readings: Readings) -> np.ndarray:
        nodes = lane_node_features(
            torch.as_tensor(readings.occupancy), torch.as_tensor(readings.speed), self.layout.road_speed_limit
        )
        return nodes.flatten().numpy()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self.schedule.reseed(seed)
        demand_seed = self.schedule.next_seed()
        self._clipped = 0
        readings = self.session.reset(demand_seed)
        return self._features(readings), {"demand_seed": demand_seed, "time": self.session.time}

    def step(self, action):
        c = self.config
        limits, clipped = clip_limits(action, c.v_min, c.v_max, len(self.session.controlled_lanes))
        self._clipped += clipped
        result = self.session.advance(limits)
        info: dict[str, Any] = {"v_ma": result.v_ma, "npc_share": result.npc_share, "time": self.session.time}
        if result.done:
            info.update(self.session.metrics.as_dict())
            info["clipped_actions"] = float(self._clipped)
        # the window's end is a time limit: truncated, not terminated
        return self._features(result.readings), float(result.reward), False, result.done, info

    def close(self) -> None:
        self.session.close()


def register() -> None:
    """Register ``dvs_rg/Merge-v0`` with Gymnasium (idempotent)."""
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="dvs_rg.envs.gym_env:MergeGymEnv")
