"""The merge as a Gymnasium environment, ``dvs_rg/Merge-v0``, for any RL library.

Same simulation, seeds, action checks and features as the TorchRL :class:`MergeEnv`.
Observation: ``Box(44,)`` (occupancy, speed / road limit per state lane); action:
``Box(5,)`` of speed limits in m/s. Each step's ``info`` holds the limits posted
(``limits``, m/s, the action clipped to the box); the final step's holds the episode's
``tst``, ``awt``, ``bt``, ``npc`` and ``delay`` (and backlog, teleports, clipped actions).

``preset="lanedrop_eidm"`` (a file of ``conf/scenario/``) picks a scenario as the Hydra runs
do, and ``road="PATH/road.yaml"`` a road of one's own (docs/guide/roads.md); ``reward`` is one of ``env.reward.form``'s (:mod:`dvs_rg.envs.rewards`, the TorchRL env's
too): ``"system"`` is the training reward of the congested experiments (−vehicles in the
system per interval / ``system_ref``), so an outside library (Stable-Baselines3) trains on
what DVS-RG trains on; ``"hybrid"`` is TD3LVSL's (``w_efficiency``, ``w_risk``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from dvs_rg import ENV_ID, register  # noqa: F401 (their home is the package)
from dvs_rg.config.seeds import DEMAND_POOL
from dvs_rg.core.errors import check
from dvs_rg.envs import rewards
from dvs_rg.envs.episodes import DemandSchedule, clip_limits
from dvs_rg.envs.features import lane_node_features
from dvs_rg.sim.config import SimConfig, sim_config
from dvs_rg.sim.session import Readings, SumoSession


class MergeGymEnv(gym.Env):
    """Gymnasium front end of the merge; one step is one control interval."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        config: SimConfig | None = None,
        demand_seeds: Sequence[int] | None = None,
        demand_pool: int = DEMAND_POOL,
        *,
        preset: str | None = None,
        road: str | None = None,
        reward: str = "paper",
        system_ref: float = 200.0,
        w_efficiency: float = 0.5,
        w_risk: float = 0.5,
        **overrides: Any,
    ) -> None:
        check(reward in rewards.REWARDS, "reward", reward, f"one of {rewards.REWARDS}")
        rewards.check_hybrid_weights(w_efficiency, w_risk)
        self._weights = (float(w_efficiency), float(w_risk))
        check(config is None or preset is None, "preset", preset, "None when a config is given")
        check(road is None or (config is None and preset is None), "road", road, "None when a config or preset is given")
        if road is not None:  # a road file: its own window where it names one, the package's defaults else
            preset = road
        if preset is not None:
            from dvs_rg.config.presets import scenario_preset  # the presets of conf/scenario/

            config = scenario_preset(preset, [f"{k}={v}" for k, v in overrides.items()])[1]
        self.config = config or sim_config(**overrides)
        self.reward_form = reward
        self._system_scale = rewards.system_scale(self.config.control_interval, system_ref)
        self._tts_system = 0.0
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

    def _features(self, readings: Readings) -> np.ndarray:
        nodes = lane_node_features(
            torch.as_tensor(readings.occupancy), torch.as_tensor(readings.speed), self.layout.road_speed_limit
        )
        return nodes.flatten().numpy()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self.schedule.reseed(seed)
        # options={"demand_seed": s} runs demand seed s (an evaluation) outside the schedule
        demand_seed = (options or {}).get("demand_seed")
        if demand_seed is None:
            demand_seed = self.schedule.next_seed()
        readings = self.session.reset(demand_seed)
        self._tts_system = self.session.metrics.tts_system_s / 3600.0
        return self._features(readings), {"demand_seed": demand_seed, "time": self.session.time}

    def step(self, action):
        c = self.config
        limits, clipped = clip_limits(action, c.v_min, c.v_max, len(self.session.controlled_lanes))
        self.session.metrics.clipped_actions += clipped
        result = self.session.advance(limits)
        info: dict[str, Any] = {"v_ma": result.v_ma, "npc_share": result.npc_share, "time": self.session.time,
                                "limits": limits}  # fmt: skip
        reward = float(result.reward)
        if self.reward_form != "paper":
            info["paper_reward"] = reward
        if self.reward_form == "system":  # SystemTimeReward's: the step's growth of tts_system
            tts_system = self.session.metrics.tts_system_s / 3600.0
            reward = rewards.system(self._tts_system, tts_system, self._system_scale)
            self._tts_system = tts_system
        elif self.reward_form == "hybrid":  # HybridReward's
            reward = rewards.hybrid(result.v_ma, result.npc_share, *self._weights)
        if result.done:
            info.update(self.session.metrics.as_dict())
        # the window's end is a time limit: truncated, not terminated
        return self._features(result.readings), reward, False, result.done, info

    def close(self) -> None:
        self.session.close()
