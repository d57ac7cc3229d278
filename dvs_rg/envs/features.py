"""Lane-node features from raw lane readings (paper Eq. 16-18)."""

from __future__ import annotations

import torch


def lane_node_features(occupancy: torch.Tensor, speed: torch.Tensor, road_speed: float) -> torch.Tensor:
    """V: ``[..., lanes, 2]`` with (occupancy in [0, 1], speed / road speed limit) per lane."""
    return torch.stack((occupancy, speed / road_speed), dim=-1).to(torch.float32)
