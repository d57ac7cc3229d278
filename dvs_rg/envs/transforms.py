"""TensorDict transforms: lane-node features and graph inputs from the raw lane readings."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.data import Bounded, Composite, Unbounded
from torchrl.envs.transforms import Transform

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
