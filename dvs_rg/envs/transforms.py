"""TensorDict transforms: lane-node features and graph inputs from the raw lane readings."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.data import Bounded, Composite, Unbounded
from torchrl.envs.transforms import Transform

from dvs_rg.core.errors import check
from dvs_rg.envs import rewards
from dvs_rg.envs.features import lane_node_features


class LaneNodeFeatures(Transform):
    """Adds ``lane_nodes`` V ``[lanes, 2]``, the flat ``observation`` ``[2·lanes]`` and,
    with ``adjacency`` given, the constant lane graph E ``[lanes, lanes]``.

    Reads ``lane_occupancy`` (fraction) and ``lane_speed`` (m/s). The flat vector interleaves
    (occupancy, speed) per lane, in the layout's lane order (paper Eq. 16).
    """

    def __init__(
        self,
        road_speed: float,
        adjacency: torch.Tensor | None = None,
        in_keys=("lane_occupancy", "lane_speed"),
        out_keys=("lane_nodes", "observation", "adjacency"),
    ) -> None:
        super().__init__(in_keys=list(in_keys), out_keys=list(out_keys))
        self.road_speed = float(road_speed)
        if adjacency is not None:
            self.register_buffer("adjacency", torch.as_tensor(adjacency, dtype=torch.float32))
        else:
            self.adjacency = None

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        occupancy = next_tensordict.get(self.in_keys[0])
        speed = next_tensordict.get(self.in_keys[1])
        nodes = lane_node_features(occupancy, speed, self.road_speed)
        next_tensordict.set(self.out_keys[0], nodes)
        next_tensordict.set(self.out_keys[1], nodes.flatten(-2, -1))
        if self.adjacency is not None:
            batch = nodes.shape[:-2]
            next_tensordict.set(self.out_keys[2], self.adjacency.expand(*batch, *self.adjacency.shape))
        return next_tensordict

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict_reset)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        source = observation_spec[self.in_keys[0]]
        lanes = source.shape[-1]
        batch = source.shape[:-1]
        device = source.device
        observation_spec[self.out_keys[0]] = Bounded(
            0.0, 2.0, shape=(*batch, lanes, 2), dtype=torch.float32, device=device
        )
        observation_spec[self.out_keys[1]] = Bounded(
            0.0, 2.0, shape=(*batch, 2 * lanes), dtype=torch.float32, device=device
        )
        if self.adjacency is not None:
            observation_spec[self.out_keys[2]] = Unbounded(
                shape=(*batch, lanes, lanes), dtype=torch.float32, device=device
            )
        return observation_spec


class SharedLimit(Transform):
    """One speed limit for every controlled lane (VS-PPO): the policy's ``[1]`` action is
    broadcast to the environment's ``[lanes]``."""

    def __init__(self, lanes: int) -> None:
        super().__init__(in_keys_inv=["action"], out_keys_inv=["action"])
        self.lanes = lanes

    def _inv_apply_transform(self, action: torch.Tensor) -> torch.Tensor:
        return action.expand(*action.shape[:-1], self.lanes)

    def transform_action_spec(self, action_spec: Composite) -> Composite:
        spec = action_spec["action"]
        action_spec["action"] = Bounded(
            spec.space.low[..., :1],
            spec.space.high[..., :1],
            shape=(*spec.shape[:-1], 1),
            dtype=spec.dtype,
            device=spec.device,
        )
        return action_spec


class LaneDensity(Transform):
    """Adds ``density`` ``[lanes]``: each lane's density as a share of jam density.

    Density is estimated from the detector occupancy, k = occupancy / ℓ (veh/m, ℓ the mean
    vehicle length plus gap), so k / k_jam with k_jam = 1 / ℓ is the occupancy itself: the
    density-only state of TD3LVSL (Lu et al. 2023) drops the speeds, not a unit.
    """

    def __init__(self, in_key: str = "lane_occupancy", out_key: str = "density") -> None:
        super().__init__(in_keys=[in_key], out_keys=[out_key])

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        next_tensordict.set(self.out_keys[0], next_tensordict.get(self.in_keys[0]).clone())
        return next_tensordict

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict_reset)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        source = observation_spec[self.in_keys[0]]
        observation_spec[self.out_keys[0]] = Bounded(
            0.0, 1.0, shape=source.shape, dtype=torch.float32, device=source.device
        )
        return observation_spec


class QuantizeLimits(Transform):
    """Posts limits in steps: the policy's continuous action is rounded to the nearest
    ``low + k·step`` inside [low, high] before it reaches SUMO (DVS-DDPG's 5-mph steps).
    The collected ``action`` stays the continuous one the actor produced."""

    def __init__(self, low: float, high: float, step: float) -> None:
        check(step > 0 and step <= high - low, "env.action_step", step, f"a step in (0, {high - low}] m/s")
        super().__init__(in_keys_inv=["action"], out_keys_inv=["action"])
        self.low, self.high, self.step = float(low), float(high), float(step)

    def _inv_apply_transform(self, action: torch.Tensor) -> torch.Tensor:
        steps = torch.round((action - self.low) / self.step)
        return (self.low + steps * self.step).clamp(self.low, self.high)


class HybridReward(Transform):
    """TD3LVSL's hybrid reward (after Lu et al. 2023; their exact form is not at hand):

    r = w_efficiency · v̄_MA − w_risk · (1 − N̄PC),

    v̄_MA the interval's merge-area efficiency term and 1 − N̄PC the interval's mean share of
    vehicles whose time-to-collision is under the threshold (the TTC-based crash risk).
    Replaces ``reward``; evaluation always scores the paper's reward.
    """

    def __init__(self, w_efficiency: float, w_risk: float) -> None:
        rewards.check_hybrid_weights(w_efficiency, w_risk)
        super().__init__(in_keys=["v_ma", "npc_share"], out_keys=["reward"])
        self.w_efficiency, self.w_risk = float(w_efficiency), float(w_risk)

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        if "reward" in next_tensordict.keys():  # noqa: SIM118 (a TensorDict has no `in`)
            v_ma, safe = next_tensordict.get("v_ma"), next_tensordict.get("npc_share")
            next_tensordict.set("reward", rewards.hybrid(v_ma, safe, self.w_efficiency, self.w_risk))
        return next_tensordict

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return tensordict_reset


class SystemTimeReward(Transform):
    """A reward that tracks the system's total time: r = −N̄ / ``ref``, N̄ the mean number of
    vehicles in the network or waiting to be inserted over the interval, read as the step's
    growth of ``metrics.tts_system``. The episode's return is −TTS_system·3600 / (Δt·ref),
    so a policy that holds traffic outside the network gains nothing by it.
    Replaces ``reward``; evaluation always scores the paper's reward.
    """

    def __init__(self, control_interval: float, ref: float) -> None:
        self.scale = rewards.system_scale(control_interval, ref)
        super().__init__(in_keys=[("metrics", "tts_system")], out_keys=["reward"])

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        key = ("metrics", "tts_system")
        next_tensordict.set("reward", rewards.system(tensordict.get(key), next_tensordict.get(key), self.scale))
        return next_tensordict

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return tensordict_reset
