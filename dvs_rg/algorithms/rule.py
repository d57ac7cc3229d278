"""DVS-Rule: a lane-level rule-based controller (paper §IV-C, after Yuan et al. 2022).

Each controlled (DSA) lane looks at the lanes it feeds downstream, within ``depth`` hops of
the lane graph (default 2: the AA lane and the MA lane after it). With ``o`` their highest
occupancy and ``q`` the flow of the first downstream lane, estimated as
``q = occupancy · speed · 3600 / effective_length`` (veh/h),

- ``o >= occupancy_high`` → ``v_low`` (the queue reaches back: meter hard);
- ``o >= occupancy_mid`` and ``q >= flow_high`` → ``v_mid`` (near capacity: harmonise);
- otherwise ``v_max`` (free flow: no restriction).

The readings are the interval means the learned controllers see (``lane_occupancy`` as a
fraction, ``lane_speed`` in m/s). Limits default to 5-mph steps inside [v_min, v_max].
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase

from dvs_rg.config.controller_settings import RuleConfig, RuleSchema  # noqa: F401 (its settings' home)
from dvs_rg.core.errors import check
from dvs_rg.scenario.layout import Layout


def downstream_lanes(layout: Layout, depth: int) -> list[list[int]]:
    """For each controlled lane, the state lanes it feeds within ``depth`` hops, nearest first."""
    index = {lane: i for i, lane in enumerate(layout.lane_ids)}
    feeds: dict[int, list[int]] = {}
    for src, dst in layout.connections:
        feeds.setdefault(index[src], []).append(index[dst])
    result = []
    for lane in layout.controlled_lanes:
        frontier, seen = [index[lane]], []
        for _ in range(depth):
            frontier = [j for i in frontier for j in feeds.get(i, [])]
            seen += frontier
        result.append(seen)
    return result


class RuleController:
    """A policy over raw lane readings: writes ``action`` (one limit per controlled lane)."""

    def __init__(self, layout: Layout, v_min: float, v_max: float, config: RuleConfig | None = None) -> None:
        self.config = config or RuleConfig()
        c = self.config
        check(v_min <= c.v_low and c.v_mid <= v_max, "v_low, v_mid", (c.v_low, c.v_mid),
              f"inside [v_min={v_min}, v_max={v_max}]")  # fmt: skip
        self.v_max = v_max
        self.downstream = downstream_lanes(layout, c.depth)
        for lane, lanes in zip(layout.controlled_lanes, self.downstream, strict=True):
            check(bool(lanes), "controlled lane", lane, "a lane that feeds state lanes downstream")

    def limits(self, occupancy: torch.Tensor, speed: torch.Tensor) -> torch.Tensor:
        """Limits ``[..., controlled]`` from readings ``[..., lanes]``."""
        c = self.config
        out = []
        for lanes in self.downstream:
            o = occupancy[..., lanes].max(-1).values
            first = lanes[0]
            q = occupancy[..., first] * speed[..., first] * 3600.0 / c.effective_length
            limit = torch.full_like(o, self.v_max)
            limit = torch.where(
                (o >= c.occupancy_mid) & (q >= c.flow_high), torch.full_like(o, c.v_mid), limit
            )
            limit = torch.where(o >= c.occupancy_high, torch.full_like(o, c.v_low), limit)
            out.append(limit)
        return torch.stack(out, -1)

    def __call__(self, td: TensorDictBase) -> TensorDictBase:  # torchrl matches the name "td"
        td["action"] = self.limits(td["lane_occupancy"], td["lane_speed"]).to(torch.float32)
        return td
